"""Matplotlib plumbing for the report: figures, backend styles, PNG and GIF data URIs.

matplotlib is imported on first use, never at import of :mod:`pushpose.reports`. Figures are
made with :class:`matplotlib.figure.Figure` on an Agg canvas, not with pyplot, so building a
report neither switches nor depends on the caller's matplotlib backend and leaves no open
figures behind.
"""

from __future__ import annotations

import base64
import io
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "BackendStyle",
    "backend_styles",
    "figure",
    "gif_data_uri",
    "png_data_uri",
    "style",
]

PNG_DPI = 100

_KNOWN = {"analytic": "#222222", "mujoco": "#1f77b4", "pymunk": "#e6750b"}
_OTHERS = ("#2ca02c", "#9467bd", "#d62728", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
_LINESTYLES = ("--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 1)))
_MARKERS = ("o", "s", "^", "D", "v", "P", "X")


@dataclass(frozen=True)
class BackendStyle:
    """How one backend is drawn in every figure."""

    color: str
    linestyle: Any
    marker: str
    zorder: float

    def line(self, **kw: Any) -> dict[str, Any]:
        """Keyword arguments for ``Axes.plot`` of a line of this backend."""
        return {"color": self.color, "linestyle": self.linestyle, "zorder": self.zorder, **kw}


def backend_styles(backends: Sequence[str]) -> dict[str, BackendStyle]:
    """Stable styles: the analytic reference solid and dark, engines coloured and dashed."""
    out: dict[str, BackendStyle] = {}
    k = 0
    for i, name in enumerate(backends):
        if name == "analytic":
            out[name] = BackendStyle("#222222", "-", "", 3.0)
            continue
        color = _KNOWN.get(name) or _OTHERS[k % len(_OTHERS)]
        if name not in _KNOWN:
            k += 1
        j = i - 1 if "analytic" in backends[:i] else i
        out[name] = BackendStyle(
            color, _LINESTYLES[j % len(_LINESTYLES)], _MARKERS[j % len(_MARKERS)], 4.0 + j
        )
    return out


STYLE = {
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.facecolor": "white",
    "savefig.facecolor": "white",
    "legend.framealpha": 0.85,
    "legend.borderaxespad": 0.3,
}


def style():
    """A context manager applying the report's matplotlib style (restored on exit)."""
    import matplotlib

    return matplotlib.rc_context(STYLE)


def figure(width: float, height: float, **subplots: Any):
    """A new Agg figure (inches) and its axes from ``Figure.subplots(**subplots)``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(**subplots) if subplots else fig.add_subplot()
    return fig, axes


def png_data_uri(fig, dpi: int = PNG_DPI) -> str:
    """The figure as a ``data:image/png;base64,...`` URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def gif_data_uri(fig, update: Callable[[int], Any], frames: int, fps: float = 10, dpi: int = 60) -> str:
    """Animate ``fig`` by calling ``update(i)`` before each frame; a ``data:image/gif`` URI.

    Frames are grabbed by :class:`matplotlib.animation.PillowWriter` into a temporary file.
    The layout is computed once, on the first frame, then frozen (a constrained layout per
    frame would triple the cost).
    """
    from matplotlib.animation import PillowWriter

    writer = PillowWriter(fps=fps)
    with tempfile.TemporaryDirectory(prefix="pushpose-report-") as tmp:
        path = Path(tmp) / "push.gif"
        with writer.saving(fig, str(path), dpi):
            for i in range(frames):
                update(i)
                writer.grab_frame()
                if i == 0:
                    fig.set_layout_engine("none")
        data = path.read_bytes()
    return "data:image/gif;base64," + base64.b64encode(data).decode("ascii")
