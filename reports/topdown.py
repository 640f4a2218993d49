"""The pushes seen from above: object outlines at a few instants and the finger's path, every
backend overlaid, for the chosen samples of each scenario."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData
from pushpose.reports.drawing import drawn_at, push_shapes
from pushpose.reports.html import render

__all__ = ["TopDownSection"]


class TopDownSection(Section):
    """Outlines at ``instants`` times and the finger path, per backend, per chosen sample."""

    id = "topdown"
    title = "Pushes from above"
    instants = 6

    def get_context(self, data: ReportData) -> dict[str, Any]:
        groups: dict[str, list[dict[str, Any]]] = {}
        for ch in data.chosen:
            shapes = push_shapes(data.scenario_of_sample(ch.scenario, ch.sample))
            ref = data.trajectory(ch.scenario, ch.sample, REFERENCE)
            pushes = {
                b: tr for b in data.backends if (tr := data.trajectory(ch.scenario, ch.sample, b)) is not None
            }
            if shapes is None or not pushes:
                continue
            base = ref if ref is not None else next(iter(pushes.values()))
            t = base["t"].to_numpy(float)
            times = np.linspace(t[0], t[-1], self.instants)
            drawn = {}
            for b, tr in pushes.items():
                drawn[b] = {
                    **drawn_at(shapes, tr, times),
                    "finger_path": tr[["finger_x", "finger_y"]].to_numpy(float),
                    "centroid_path": tr[["x", "y"]].to_numpy(float),
                    "t": tr["t"].to_numpy(float),
                }
            groups.setdefault(ch.scenario, []).append(
                {
                    "label": ch.label,
                    "role": ch.role,
                    "times": times,
                    "drawn": drawn,
                    "finger_closed": shapes.finger_closed,
                }
            )
        return {"groups": groups, "backends": data.backends}

    def render(self, c: Mapping[str, Any]) -> str:
        if not c["groups"]:
            return render("topdown.html.j2", figures=[])
        from pushpose.reports.figures import backend_styles, figure, png_data_uri

        styles = backend_styles(c["backends"])
        out = []
        for name, items in c["groups"].items():
            k = max(len(it["times"]) for it in items)
            fig, axes = figure(
                1.9 * k + 0.6, 2.05 * len(items) + 0.5, nrows=len(items), ncols=k, squeeze=False
            )
            for row, it in zip(axes, items, strict=True):
                lo, hi = _limits(it["drawn"])
                for i, ax in enumerate(row):
                    if i >= len(it["times"]):
                        ax.set_axis_off()
                        continue
                    self._panel(ax, it, i, styles)
                    ax.set_xlim(lo[0], hi[0])
                    ax.set_ylim(lo[1], hi[1])
                    ax.set_aspect("equal")
                    ax.set_xticks([])
                    ax.set_yticks([])
                    ax.spines[:].set_visible(True)
                    ax.spines[:].set_color("0.75")
                    ax.set_title(f"t = {it['times'][i]:.2f} s", fontsize=8)
                row[0].set_ylabel(it["label"].replace(f"{name} ", "", 1).replace(" (", "\n("), fontsize=7.5)
                _scale_bar(row[0], lo, hi, _panel_points(it["drawn"], 0))
            handles = [
                row_ax
                for row_ax in axes[0, 0].get_lines()
                if row_ax.get_label() and not row_ax.get_label().startswith("_")
            ]
            fig.legend(
                handles,
                [h.get_label() for h in handles],
                loc="outside upper center",
                ncols=len(handles),
                frameon=False,
            )
            uri = png_data_uri(fig)
            out.append({"uri": uri, "scenario": name})
        return render("topdown.html.j2", figures=out)

    @staticmethod
    def _panel(ax, it: Mapping[str, Any], i: int, styles) -> None:
        for b, d in it["drawn"].items():
            st = styles[b]
            ref = b == REFERENCE
            obj, f = d["object"][i], d["finger"][i]
            if ref:
                ax.fill(*obj.T, color="0.85", lw=0, zorder=1)
                if it["finger_closed"]:
                    ax.fill(*f.T, color="0.6", alpha=0.5, lw=0, zorder=1)
            ax.plot(
                *obj.T, color=st.color, ls=st.linestyle, lw=1.3 if ref else 1.1, zorder=st.zorder, label=b
            )
            ax.plot(*f.T, color=st.color, lw=0.9, ls=st.linestyle, zorder=st.zorder)
            ax.plot(*d["finger_path"].T, color=st.color, lw=0.6, alpha=0.5, zorder=st.zorder)
            tr = d["centroid_path"]
            n = int(np.searchsorted(d["t"], it["times"][i], side="right"))
            ax.plot(*tr[:n].T, color=st.color, lw=0.8, ls=":", zorder=st.zorder)


def _limits(drawn: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    pts = np.concatenate(
        [
            np.concatenate([d["object"].reshape(-1, 2), d["finger"].reshape(-1, 2), d["finger_path"]])
            for d in drawn.values()
        ]
    )
    pts = pts[np.isfinite(pts).all(axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.06 * float((hi - lo).max()) + 1e-3
    return lo - pad, hi + pad


def _panel_points(drawn: Mapping[str, Any], i: int) -> np.ndarray:
    """Every point drawn in panel ``i`` (outlines, fingers, paths), (k, 2) m."""
    pts = [
        np.concatenate([d["object"][i], d["finger"][i], d["finger_path"], d["centroid_path"]])
        for d in drawn.values()
    ]
    out = np.concatenate(pts) if pts else np.zeros((0, 2))
    return out[np.isfinite(out).all(axis=1)]


def _scale_bar(ax, lo: np.ndarray, hi: np.ndarray, drawn: np.ndarray | None = None) -> None:
    """A bar of a round length, about a quarter of the panel, with its label on a white ground,
    in the corner where the least is drawn (``drawn``: (k, 2) points of the panel)."""
    span = float(hi[0] - lo[0])
    nice = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0]
    length = max([n for n in nice if n <= 0.3 * span] or [nice[0]])
    text = f"{length * 100:g} cm" if length < 1 else f"{length:g} m"
    w, h = hi - lo
    corners = []  # (x0, y0 of the bar, the box bar and label take, label above or below)
    for cx in (0, 1):
        for cy in (0, 1):
            x0 = lo[0] + 0.05 * w if cx == 0 else hi[0] - 0.05 * w - length
            y0 = lo[1] + 0.05 * h if cy == 0 else hi[1] - 0.05 * h
            box_lo = np.array([x0 - 0.02 * w, y0 - (0.02 if cy == 0 else 0.14) * h])
            box_hi = np.array([x0 + length + 0.02 * w, y0 + (0.14 if cy == 0 else 0.02) * h])
            corners.append((x0, y0, box_lo, box_hi, cy == 0))
    if drawn is not None and len(drawn):

        def crowd(c) -> int:
            return int(((drawn >= c[2]) & (drawn <= c[3])).all(axis=1).sum())

        x0, y0, _, _, above = min(corners, key=crowd)  # ties: the first, bottom left
    else:
        x0, y0, _, _, above = corners[0]
    ax.plot([x0, x0 + length], [y0, y0], color="0.1", lw=2, solid_capstyle="butt", zorder=10)
    ax.annotate(
        text,
        (x0 + length / 2, y0),
        xytext=(0, 2 if above else -2),
        textcoords="offset points",
        ha="center",
        va="bottom" if above else "top",
        fontsize=6.5,
        zorder=11,
        bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.85},
    )
