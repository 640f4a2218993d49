"""One push animated, every backend overlaid: object outline and finger per backend (GIF)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pushpose.reports.base import Section
from pushpose.reports.data import REFERENCE, ReportData
from pushpose.reports.drawing import drawn_at, push_shapes
from pushpose.reports.html import render

__all__ = ["AnimationSection"]


class AnimationSection(Section):
    """A small GIF (``frames`` frames) of the first chosen sample, ``size_in`` x ``dpi`` =
    420 pixels wide: the width the report shows it at (``figure.anim img``), so the browser
    neither scales it up (blurred) nor down."""

    id = "animation"
    title = "Animation"
    frames = 32
    fps = 8
    dpi = 100
    size_in = 4.2

    def get_context(self, data: ReportData) -> dict[str, Any]:
        for ch in data.chosen:
            shapes = push_shapes(data.scenario_of_sample(ch.scenario, ch.sample))
            pushes = {
                b: tr for b in data.backends if (tr := data.trajectory(ch.scenario, ch.sample, b)) is not None
            }
            if shapes is None or not pushes:
                continue
            base = pushes.get(REFERENCE, next(iter(pushes.values())))
            t_end = max(float(tr["t"].iloc[-1]) for tr in pushes.values())
            times = np.linspace(float(base["t"].iloc[0]), t_end, self.frames)
            drawn = {}
            for b, tr in pushes.items():
                drawn[b] = {
                    **drawn_at(shapes, tr, times),
                    "end": float(tr["t"].iloc[-1]),
                }
            pts = np.concatenate(
                [
                    np.concatenate([d["object"].reshape(-1, 2), d["finger"].reshape(-1, 2)])
                    for d in drawn.values()
                ]
            )
            pts = pts[np.isfinite(pts).all(axis=1)]
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            centre, half = (lo + hi) / 2, (hi - lo).max() / 2 * 1.08 + 1e-3
            return {
                "label": ch.label,
                "times": times,
                "drawn": drawn,
                "limits": (centre - half, centre + half),
                "backends": data.backends,
                "finger_closed": shapes.finger_closed,
            }
        return {"label": None}

    def render(self, c: Mapping[str, Any]) -> str:
        if c["label"] is None:
            return render("animation.html.j2", figure=None)
        from pushpose.reports.figures import backend_styles, figure, gif_data_uri

        styles = backend_styles(c["backends"])
        fig, ax = figure(self.size_in, self.size_in)
        (x0, y0), (x1, y1) = c["limits"]
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.grid(False)
        ax.locator_params(nbins=4)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        artists = {}
        for b, d in c["drawn"].items():
            st = styles[b]
            ref = b == REFERENCE
            fill = None
            if ref:
                (fill,) = ax.fill(*d["object"][0].T, color="0.86", lw=0, zorder=1)
            (obj,) = ax.plot(
                *d["object"][0].T,
                color=st.color,
                ls=st.linestyle,
                lw=1.8 if ref else 1.4,
                label=b,
                zorder=st.zorder,
            )
            if c["finger_closed"]:
                (fing,) = ax.fill(
                    *d["finger"][0].T,
                    facecolor="0.6" if ref else "none",
                    alpha=0.6 if ref else 1.0,
                    edgecolor=st.color,
                    lw=1,
                    ls=st.linestyle,
                    zorder=st.zorder,
                )
            else:
                (fing,) = ax.plot(*d["finger"][0].T, color=st.color, lw=2.5)
            artists[b] = (obj, fing, fill)
        # below the axes, never over the object
        fig.legend(loc="outside lower center", ncols=len(artists), fontsize=7, frameon=False)
        title = ax.set_title("", fontsize=8)
        times = c["times"]

        def update(i: int):
            for b, (obj, fing, fill) in artists.items():
                d = c["drawn"][b]
                obj.set_data(*d["object"][i].T)
                if fill is not None:
                    fill.set_xy(d["object"][i])
                if c["finger_closed"]:
                    fing.set_xy(d["finger"][i])
                else:
                    fing.set_data(*d["finger"][i].T)
            title.set_text(f"t = {times[i]:.2f} s")
            return []

        uri = gif_data_uri(fig, update, frames=len(times), fps=self.fps, dpi=self.dpi)
        return render("animation.html.j2", figure={"uri": uri, "label": c["label"], "frames": len(times)})
