"""Bad-input audit of every ``pushpose`` command, as an outside tester would run it.

Each case runs the installed ``pushpose`` console command in a subprocess (in a fresh
temporary folder) with one bad input and checks the project's rule for bad input: exit
code 2, exactly one line on stderr (no traceback) naming the file and key (or the flag),
and no output left behind (an ``--out`` that did not exist stays absent or empty; an
existing file is left as it was).

Run from the repository root::

    .venv/bin/python reports/audit/bad_input_audit.py [--out reports/audit/bad-input.txt] [-k SUBSTRING]

It writes the table (one row per case: verdict, exit code, the first line of stderr, the
command) and prints the summary. Cases fail at validation wherever they can; the few that
reach an engine push a 0.02 s motion. A case that could allocate without bound runs under
an address-space limit (``MEMORY_LIMIT_BYTES``) so that, before its fix, it fails quickly
instead of exhausting the shared machine.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
PUSHPOSE = str(Path(sys.executable).parent / "pushpose")
#: address-space limit (bytes) of the cases marked ``limit_memory``
MEMORY_LIMIT_BYTES = 4 * 2**30
TIMEOUT_S = 120.0

# --------------------------------------------------------------------------------------
# a tiny TOML writer (scalars, lists, inline tables in lists, nested tables)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def dumps(data: dict[str, Any], prefix: str = "") -> str:
    """TOML text of ``data`` (tables after scalars, as TOML needs)."""
    lines = [f"{k} = {_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        if isinstance(v, dict):
            name = f"{prefix}.{k}" if prefix else k
            out += f"\n[{name}]\n" + dumps(v, name)
    return out


def base() -> dict[str, Any]:
    """A valid scenario (the Figure 5 triangle, no sweep, a 0.02 s push)."""
    return {
        "name": "audit",
        "object": {"shape": "polygon", "vertices": [[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]], "mass": 0.1},
        "finger": {"shape": "disc", "radius": 0.01},
        "plane": {"mu": 0.3},
        "contact": {"mu": 0.0},
        "start": {"s0": 0.05, "u0": 90.0},
        "motion": {"acceleration": [0.0, 0.2], "duration": 0.02},
        "output": {"dt": 0.01},
    }


def edit(path: str, value: Any, data: dict[str, Any] | None = None) -> dict[str, Any]:
    """``data`` (default :func:`base`) with the dotted key ``path`` set to ``value``
    (``DELETE`` removes it); missing tables are created."""
    d = base() if data is None else data
    keys = path.split(".")
    t = d
    for k in keys[:-1]:
        t = t.setdefault(k, {})
    if value is DELETE:
        t.pop(keys[-1], None)
    else:
        t[keys[-1]] = value
    return d


DELETE = object()

# --------------------------------------------------------------------------------------
# cases


@dataclass
class Case:
    """One bad input: ``argv`` after ``pushpose`` ({d} is the case's folder), the files to
    create there first, the substrings the error line must contain, and the outputs that
    must not appear (``fresh``) or must be left unchanged (``kept``)."""

    id: str
    argv: list[str]
    files: dict[str, str | bytes | Callable[[Path], None]] = field(default_factory=dict)
    expect: tuple[str, ...] = ()
    fresh: tuple[str, ...] = ()
    kept: tuple[str, ...] = ()
    limit_memory: bool = False
    timeout: float = TIMEOUT_S


CASES: list[Case] = []


def case(*args: Any, **kw: Any) -> None:
    CASES.append(Case(*args, **kw))


def sim(
    cid: str, data: dict[str, Any] | str | bytes, expect: tuple[str, ...], *extra: str, **kw: Any
) -> None:
    """A ``simulate`` case on the scenario ``data`` (a mapping, or raw file contents)."""
    content = dumps(data) if isinstance(data, dict) else data
    case(
        cid,
        ["simulate", "{d}/s.toml", "--out", "{d}/out.csv", "--quiet", *extra],
        files={"s.toml": content},
        expect=("s.toml", *expect),
        fresh=("out.csv",),
        **kw,
    )


def _chmod0(name: str) -> Callable[[Path], None]:
    def make(d: Path) -> None:
        p = d / name
        p.write_text(dumps(base()))
        p.chmod(0)

    return make


def _folder(name: str) -> Callable[[Path], None]:
    return lambda d: (d / name).mkdir()


# --- the scenario file itself
case(
    "file-missing",
    ["simulate", "{d}/nope.toml", "--out", "{d}/out.csv"],
    expect=("nope.toml",),
    fresh=("out.csv",),
)
case(
    "file-is-folder",
    ["simulate", "{d}/s.toml", "--out", "{d}/out.csv"],
    files={"s.toml": _folder("s.toml")},
    expect=("s.toml",),
    fresh=("out.csv",),
)
if os.geteuid() != 0:
    case(
        "file-unreadable",
        ["simulate", "{d}/s.toml", "--out", "{d}/out.csv"],
        files={"s.toml": _chmod0("s.toml")},
        expect=("s.toml",),
        fresh=("out.csv",),
    )
sim("toml-malformed", "name = \n[object\n", ("malformed",))
sim("toml-not-utf8", b'name = "\xff\xfe"\n', ())
sim("toml-binary", bytes(range(256)), ())
sim("toml-empty", "", ("name",))
sim("toml-duplicate-key", dumps(base()) + "\n[plane]\nmu = 0.2\n", ("malformed",))

# --- top level
sim("top-unknown-key", edit("colour", "red"), ("colour",))
sim("top-unknown-table", edit("extra.x", 1), ("extra",))
sim("name-missing", edit("name", DELETE), ("name",))
sim("name-number", edit("name", 3), ("name",))
sim("name-bad-chars", edit("name", "a b/c"), ("name",))
sim("name-empty", edit("name", ""), ("name",))
sim("description-list", edit("description", ["x"]), ("description",))
for table in ("object", "finger", "plane", "start", "motion"):
    sim(f"{table}-missing", edit(table, DELETE), (table,))
    sim(f"{table}-not-table", edit(table, [1, 2]), (table,))
for table in ("contact", "output", "sweep", "tolerance", "backends"):
    sim(f"{table}-not-table", edit(table, 5), (table,))
for table, key in (
    ("object", "colour"),
    ("finger", "colour"),
    ("plane", "colour"),
    ("contact", "colour"),
    ("start", "colour"),
    ("motion", "colour"),
    ("output", "colour"),
    ("plane.pressure", "colour"),
):
    sim(f"{table}-unknown-key", edit(f"{table}.{key}", 1), (f"{table}.{key}",))

# --- object
sim("object-shape-bad", edit("object.shape", "circle"), ("object.shape",))
sim("object-shape-number", edit("object.shape", 1), ("object.shape",))
sim("object-vertices-missing", edit("object.vertices", DELETE), ("object.vertices",))
sim("object-vertices-string", edit("object.vertices", "square"), ("object.vertices",))
sim("object-vertices-table", edit("object.vertices", {"a": 1}), ("object.vertices",))
sim("object-vertices-two", edit("object.vertices", [[0.0, 0.0], [0.1, 0.0]]), ("object.vertices",))
sim("object-vertices-empty", edit("object.vertices", []), ("object.vertices",))
sim(
    "object-vertex-three-numbers",
    edit("object.vertices", [[0.0, 0.0, 0.0], [0.1, 0.0], [0.0, 0.1]]),
    ("object.vertices[0]",),
)
sim(
    "object-vertex-string",
    edit("object.vertices", [["a", 0.0], [0.1, 0.0], [0.0, 0.1]]),
    ("object.vertices[0][0]",),
)
sim(
    "object-vertex-nan",
    edit("object.vertices", [[math.nan, 0.0], [0.1, 0.0], [0.0, 0.1]]),
    ("object.vertices[0][0]",),
)
sim(
    "object-vertex-inf",
    edit("object.vertices", [[0.0, 0.0], [math.inf, 0.0], [0.0, 0.1]]),
    ("object.vertices[1][0]",),
)
sim(
    "object-vertex-bool",
    edit("object.vertices", [[True, 0.0], [0.1, 0.0], [0.0, 0.1]]),
    ("object.vertices[0][0]",),
)
sim(
    "object-nonconvex",
    edit("object.vertices", [[0.0, 0.0], [0.1, 0.0], [0.05, 0.02], [0.1, 0.1], [0.0, 0.1]]),
    ("object.vertices",),
)
sim("object-collinear", edit("object.vertices", [[0.0, 0.0], [0.05, 0.0], [0.1, 0.0]]), ("object.vertices",))
sim(
    "object-duplicate-vertex",
    edit("object.vertices", [[0.0, 0.0], [0.12, 0.0], [0.12, 0.0], [0.04, 0.09]]),
    ("object.vertices",),
)
sim(
    "object-self-intersecting",
    edit("object.vertices", [[0.0, 0.0], [0.1, 0.1], [0.1, 0.0], [0.0, 0.1]]),
    ("object.vertices",),
)
sim(
    "object-tiny",
    edit("start.s0", 2e-12, edit("object.vertices", [[0.0, 0.0], [1e-12, 0.0], [0.0, 1e-12]])),
    (),
)
sim("object-mass-zero", edit("object.mass", 0.0), ("object.mass",))
sim("object-mass-negative", edit("object.mass", -1.0), ("object.mass",))
sim("object-mass-string", edit("object.mass", "heavy"), ("object.mass",))
sim("object-mass-nan", edit("object.mass", math.nan), ("object.mass",))


def ellipse_data() -> dict[str, Any]:
    """:func:`base` with an ellipse object (semi-axes 5 cm and 3 cm)."""
    return edit("object", {"shape": "ellipse", "semi_axes": [0.05, 0.03]})


ellipse = ellipse_data()
sim("ellipse-vertices-key", edit("object.vertices", [[0.0, 0.0]], dict(ellipse)), ("object.vertices",))
sim(
    "ellipse-axes-missing",
    edit("object.semi_axes", DELETE, edit("object", {"shape": "ellipse"})),
    ("object.semi_axes",),
)
sim(
    "ellipse-axis-zero", edit("object", {"shape": "ellipse", "semi_axes": [0.05, 0.0]}), ("object.semi_axes",)
)
sim(
    "ellipse-axis-negative",
    edit("object", {"shape": "ellipse", "semi_axes": [-0.05, 0.03]}),
    ("object.semi_axes",),
)
sim("ellipse-axes-one", edit("object", {"shape": "ellipse", "semi_axes": [0.05]}), ("object.semi_axes",))
sim(
    "ellipse-axes-string",
    edit("object", {"shape": "ellipse", "semi_axes": "0.05,0.03"}),
    ("object.semi_axes",),
)
sim("ellipse-axis-huge", edit("object", {"shape": "ellipse", "semi_axes": [1e30, 0.03]}), ("object",))

# --- finger
sim("finger-shape-bad", edit("finger.shape", "spoon"), ("finger.shape",))
sim("finger-radius-missing", edit("finger.radius", DELETE), ("finger.radius",))
sim("finger-radius-zero", edit("finger.radius", 0.0), ("finger.radius",))
sim("finger-radius-negative", edit("finger.radius", -0.01), ("finger.radius",))
sim("finger-radius-string", edit("finger.radius", "1 cm"), ("finger.radius",))
sim("finger-radius-inf", edit("finger.radius", math.inf), ("finger.radius",))
sim("finger-radius-list", edit("finger.radius", [0.01]), ("finger.radius",))
sim("finger-disc-length-key", edit("finger.length", 0.1), ("finger.length",))
sim("finger-angle-string", edit("finger.angle", "north"), ("finger.angle",))
sim("finger-angle-nan", edit("finger.angle", math.nan), ("finger.angle",))
sim(
    "finger-ellipse-axis-zero",
    edit("finger", {"shape": "ellipse", "semi_axes": [0.02, 0.0]}),
    ("finger.semi_axes",),
)
sim("finger-ellipse-axes-missing", edit("finger", {"shape": "ellipse"}), ("finger.semi_axes",))
sim("finger-line-length-zero", edit("finger", {"shape": "line", "length": 0.0}), ("finger.length",))
sim("finger-line-length-negative", edit("finger", {"shape": "line", "length": -0.1}), ("finger.length",))
sim("finger-radius-huge", edit("finger.radius", 1e30), ("finger",))

# --- plane, contact, pressure
sim("plane-mu-missing", edit("plane.mu", DELETE), ("plane.mu",))
sim("plane-mu-negative", edit("plane.mu", -0.1), ("plane.mu",))
sim("plane-mu-string", edit("plane.mu", "high"), ("plane.mu",))
sim("plane-mu-nan", edit("plane.mu", math.nan), ("plane.mu",))
sim("plane-mu-inf", edit("plane.mu", math.inf), ("plane.mu",))
sim("plane-g-zero", edit("plane.g", 0.0), ("plane.g",))
sim("plane-g-negative", edit("plane.g", -9.81), ("plane.g",))
sim("contact-mu-negative", edit("contact.mu", -0.2), ("contact.mu",))
sim("contact-mu-bool", edit("contact.mu", True), ("contact.mu",))
sim("pressure-kind-bad", edit("plane.pressure", {"kind": "parabolic"}), ("plane.pressure.kind",))
sim("pressure-kind-missing", edit("plane.pressure", {"gradient": [1.0, 0.0]}), ("plane.pressure.kind",))
sim("pressure-linear-no-gradient", edit("plane.pressure", {"kind": "linear"}), ("plane.pressure.gradient",))
sim(
    "pressure-linear-negative-somewhere",
    edit("plane.pressure", {"kind": "linear", "gradient": [1000.0, 0.0]}),
    ("plane.pressure",),
)
sim(
    "pressure-points-two",
    edit("plane.pressure", {"kind": "points", "points": [[0.01, 0.01], [0.02, 0.02]]}),
    ("plane.pressure.points",),
)
sim(
    "pressure-points-outside",
    edit("plane.pressure", {"kind": "points", "points": [[1.0, 1.0], [1.1, 1.0], [1.0, 1.1]]}),
    ("plane.pressure",),
)
sim(
    "pressure-weights-count",
    edit(
        "plane.pressure",
        {"kind": "points", "points": [[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]], "weights": [1.0]},
    ),
    ("plane.pressure.weights",),
)
sim(
    "pressure-weight-zero",
    edit(
        "plane.pressure",
        {"kind": "points", "points": [[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]], "weights": [1.0, 0.0, 1.0]},
    ),
    ("plane.pressure.weights[1]",),
)
sim(
    "pressure-points-collinear",
    edit("plane.pressure", {"kind": "points", "points": [[0.0, 0.0], [0.01, 0.0], [0.02, 0.0]]}),
    ("plane.pressure",),
)

# --- start
sim("start-s0-missing", edit("start.s0", DELETE), ("start.s0",))
sim("start-s0-string", edit("start.s0", "middle"), ("start.s0",))
sim("start-s0-nan", edit("start.s0", math.nan), ("start.s0",))
sim("start-s0-on-vertex", edit("start.s0", 0.12), ("start.s0",))
sim("start-s0-negative", edit("start.s0", -0.05), ("start.s0",))
sim("start-s0-beyond-perimeter", edit("start.s0", 5.0), ("start.s0",))
sim("start-u0-inf", edit("start.u0", -math.inf), ("start.u0",))
sim("start-u0-string", edit("start.u0", "up"), ("start.u0",))
sim("start-u0-away", edit("start.u0", 270.0), ("u0",))
sim(
    "start-line-u0-off-end",
    edit("start", {"s0": 0.05, "u0": 0.5}, edit("finger", {"shape": "line", "length": 0.1}, ellipse_data())),
    ("start.u0",),
)

# --- motion
sim("motion-duration-zero", edit("motion.duration", 0.0), ("motion.duration",))
sim("motion-duration-negative", edit("motion.duration", -1.0), ("motion.duration",))
sim("motion-duration-nan", edit("motion.duration", math.nan), ("motion.duration",))
sim("motion-duration-huge", edit("motion.duration", 1e9), ("motion.duration",))
sim("motion-duration-missing", edit("motion.duration", DELETE), ("motion.duration",))
sim("motion-acceleration-scalar", edit("motion.acceleration", 0.2), ("motion.acceleration",))
sim("motion-acceleration-three", edit("motion.acceleration", [0.0, 0.2, 0.0]), ("motion.acceleration",))
sim("motion-acceleration-string", edit("motion.acceleration", ["0", "0.2"]), ("motion.acceleration[0]",))
sim("motion-acceleration-inf", edit("motion.acceleration", [0.0, math.inf]), ("motion.acceleration[1]",))
sim("motion-acceleration-huge", edit("motion.acceleration", [0.0, 1e300]), ("motion.acceleration",))
sim("motion-away-from-object", edit("motion.acceleration", [0.0, -0.2]), ("motion",))
sim("motion-zero", edit("motion.acceleration", [0.0, 0.0]), ("motion",))
sim("motion-sideways", edit("motion.acceleration", [0.2, 0.0]), ("motion",))
sim(
    "motion-segments-and-duration",
    edit("motion.segments", [{"duration": 0.01, "acceleration": [0.0, 0.2]}]),
    ("motion.segments",),
)
sim("motion-segments-empty", edit("motion", {"segments": []}), ("motion.segments",))
sim("motion-segments-table", edit("motion", {"segments": {"duration": 1.0}}), ("motion.segments",))
sim("motion-segment-not-table", edit("motion", {"segments": [1.0]}), ("motion.segments[0]",))
sim(
    "motion-segment-unknown-key",
    edit("motion", {"segments": [{"duration": 0.01, "acceleration": [0.0, 0.2], "jerk": 1.0}]}),
    ("motion.segments[0].jerk",),
)
sim(
    "motion-segment-duration-zero",
    edit("motion", {"segments": [{"duration": 0.0, "acceleration": [0.0, 0.2]}]}),
    ("motion.segments[0].duration",),
)
sim(
    "motion-segment-no-acceleration",
    edit("motion", {"segments": [{"duration": 0.01}]}),
    ("motion.segments[0].acceleration",),
)
sim(
    "motion-segments-huge-total",
    edit("motion", {"segments": [{"duration": 400.0, "acceleration": [0.0, 0.2]}] * 2}),
    ("motion.segments",),
)

# --- output
sim("output-dt-zero", edit("output.dt", 0.0), ("output.dt",))
sim("output-dt-negative", edit("output.dt", -0.01), ("output.dt",))
sim("output-dt-string", edit("output.dt", "fast"), ("output.dt",))
sim("output-dt-tiny", edit("output.dt", 1e-12), ("output.dt",))

# --- sweep
sweep_ok = {"parameter": "start.s0", "start": 0.002, "stop": 0.337, "num": 3}


def sw(**kw: Any) -> dict[str, Any]:
    s = dict(sweep_ok)
    for k, v in kw.items():
        if v is DELETE:
            s.pop(k, None)
        else:
            s[k] = v
    return edit("sweep", s)


sim("sweep-parameter-unknown", sw(parameter="start.z0"), ("sweep.parameter",))
sim("sweep-parameter-missing", sw(parameter=DELETE), ("sweep.parameter",))
sim("sweep-parameter-number", sw(parameter=3), ("sweep.parameter",))
sim("sweep-parameter-wrong-finger", sw(parameter="finger.length"), ("sweep.parameter",))
sim("sweep-unknown-key", sw(step=0.1), ("sweep.step",))
sim("sweep-num-zero", sw(num=0), ("sweep.num",))
sim("sweep-num-negative", sw(num=-3), ("sweep.num",))
sim("sweep-num-float", sw(num=2.5), ("sweep.num",))
sim("sweep-num-string", sw(num="3"), ("sweep.num",))
sim("sweep-num-missing", sw(num=DELETE), ("sweep.num",))
sim("sweep-num-huge", sw(num=10**9), ("sweep.num",))
sim("sweep-start-string", sw(start="a"), ("sweep.start",))
sim("sweep-stop-nan", sw(stop=math.nan), ("sweep.stop",))
sim("sweep-stop-missing", sw(stop=DELETE), ("sweep.stop",))
sim("sweep-values-empty", edit("sweep", {"parameter": "start.s0", "values": []}), ("sweep.values",))
sim("sweep-values-string", edit("sweep", {"parameter": "start.s0", "values": "0.1"}), ("sweep.values",))
sim(
    "sweep-values-with-num",
    edit("sweep", {"parameter": "start.s0", "values": [0.01], "num": 3}),
    ("sweep.values",),
)
sim(
    "sweep-value-string",
    edit("sweep", {"parameter": "start.s0", "values": [0.01, "x"]}),
    ("sweep.values[1]",),
)
sim(
    "sweep-value-on-vertex",
    edit("sweep", {"parameter": "start.s0", "values": [0.01, 0.12]}),
    ("sweep.values[1]",),
)
sim(
    "sweep-mu-negative", edit("sweep", {"parameter": "plane.mu", "values": [0.1, -0.1]}), ("sweep.values[1]",)
)
sim(
    "sweep-radius-zero",
    edit("sweep", {"parameter": "finger.radius", "start": 0.0, "stop": 0.01, "num": 2}),
    ("sweep.values[0]",),
)
sim("sweep-dt-zero", edit("sweep", {"parameter": "output.dt", "values": [0.01, 0.0]}), ("sweep.values[1]",))
sim("sweep-reversed-on-vertex", sw(start=0.337, stop=0.12, num=2), ("sweep.values[1]",))
sim("sweep-mass-zero", edit("sweep", {"parameter": "object.mass", "values": [0.0]}), ("sweep.values[0]",))

# --- tolerance
sim("tolerance-negative", edit("tolerance.u_max_deg", -1.0), ("tolerance.u_max_deg",))
sim("tolerance-string", edit("tolerance.u_max_deg", "small"), ("tolerance.u_max_deg",))
sim("tolerance-nan", edit("tolerance.theta_end_deg", math.nan), ("tolerance.theta_end_deg",))
sim("tolerance-unknown-key", edit("tolerance.speed", 1.0), ("tolerance.speed",))
sim("tolerance-unknown-backend", edit("tolerance.havok", {"u_max_deg": 1.0}), ("tolerance.havok",))
sim("tolerance-backend-unknown-key", edit("tolerance.pymunk", {"speed": 1.0}), ("tolerance.pymunk.speed",))
sim(
    "tolerance-include-sensitive-string",
    edit("tolerance.include_sensitive", "yes"),
    ("tolerance.include_sensitive",),
)

# --- backends
sim("backends-unknown-backend", edit("backends.havok", {"dt": 0.001}), ("backends.havok",))
sim("backends-pymunk-not-table", edit("backends.pymunk", 3), ("backends.pymunk",))
for b in ("analytic", "pymunk", "mujoco", "drake", "bullet"):
    sim(f"backends-{b}-unknown-key", edit(f"backends.{b}.colour", 1), (f"backends.{b}.colour",))
for b, key in (
    ("analytic", "max_step"),
    ("pymunk", "dt"),
    ("mujoco", "dt"),
    ("drake", "dt"),
    ("bullet", "dt"),
):
    for label, v in (
        ("zero", 0.0),
        ("negative", -1e-3),
        ("string", "1ms"),
        ("nan", math.nan),
        ("inf", math.inf),
    ):
        sim(
            f"backends-{b}-{key}-{label}",
            edit(f"backends.{b}.{key}", v),
            (f"backends.{b}.{key}",),
            "--backend",
            b,
        )
for b in ("pymunk", "mujoco", "drake", "bullet"):
    sim(
        f"backends-{b}-support_points-zero",
        edit(f"backends.{b}.support_points", 0),
        (f"backends.{b}.support_points",),
        "--backend",
        b,
    )
    sim(
        f"backends-{b}-support_points-float",
        edit(f"backends.{b}.support_points", 10.5),
        (f"backends.{b}.support_points",),
        "--backend",
        b,
    )
    sim(
        f"backends-{b}-support_points-huge",
        edit(f"backends.{b}.support_points", 10**12),
        (f"backends.{b}.support_points",),
        "--backend",
        b,
        limit_memory=True,
    )
    sim(
        f"backends-{b}-support-enum",
        edit(f"backends.{b}.support", "stilts"),
        (f"backends.{b}.support",),
        "--backend",
        b,
    )
sim(
    "backends-mujoco-cone-enum",
    edit("backends.mujoco.cone", "round"),
    ("backends.mujoco.cone",),
    "--backend",
    "mujoco",
)
sim(
    "backends-mujoco-iterations-zero",
    edit("backends.mujoco.iterations", 0),
    ("backends.mujoco.iterations",),
    "--backend",
    "mujoco",
)
sim(
    "backends-pymunk-iterations-huge",
    edit("backends.pymunk.iterations", 10**15),
    ("backends.pymunk.iterations",),
    "--backend",
    "pymunk",
)
sim(
    "backends-drake-approx-enum",
    edit("backends.drake.contact_approximation", "magic"),
    ("backends.drake.contact_approximation",),
    "--backend",
    "drake",
)
sim(
    "backends-drake-ellipse_sides-small",
    edit("backends.drake.ellipse_sides", 3),
    ("backends.drake.ellipse_sides",),
    "--backend",
    "drake",
)
sim(
    "backends-bullet-cone-string",
    edit("backends.bullet.cone", "yes"),
    ("backends.bullet.cone",),
    "--backend",
    "bullet",
)
sim(
    "backends-bullet-iterations-zero",
    edit("backends.bullet.iterations", 0),
    ("backends.bullet.iterations",),
    "--backend",
    "bullet",
)
sim(
    "backends-analytic-formulation-enum",
    edit("backends.analytic.formulation", "magic"),
    ("backends.analytic.formulation",),
)
sim("backends-analytic-rtol-zero", edit("backends.analytic.rtol", 0.0), ("backends.analytic.rtol",))
sim(
    "backends-analytic-max_steps-float",
    edit("backends.analytic.max_steps", 1.5),
    ("backends.analytic.max_steps",),
)
sim(
    "unsupported-ellipse-finger-on-pymunk",
    edit("finger", {"shape": "ellipse", "semi_axes": [0.02, 0.01]}),
    ("backends.pymunk",),
    "--backend",
    "pymunk",
)
sim(
    "backends-bullet-feet-over-cap",
    edit("backends.bullet.support_points", 5000),
    ("backends.bullet.support_points",),
    "--backend",
    "bullet",
)
sim(
    "backends-bullet-feet-outweigh-object",
    edit("backends.bullet.foot_mass", 0.5),
    ("backends.bullet.foot_mass",),
    "--backend",
    "bullet",
)

# --- simulate flags and outputs
good = {"s.toml": dumps(base())}
case(
    "simulate-backend-unknown",
    ["simulate", "{d}/s.toml", "--backend", "havok", "--out", "{d}/o.csv"],
    files=good,
    expect=("--backend", "havok"),
    fresh=("o.csv",),
)
case(
    "simulate-backend-empty",
    ["simulate", "{d}/s.toml", "--backend", "", "--out", "{d}/o.csv"],
    files=good,
    expect=("--backend",),
    fresh=("o.csv",),
)
case(
    "simulate-out-folder",
    ["simulate", "{d}/s.toml", "--out", "{d}/o"],
    files={**good, "o": _folder("o")},
    expect=("--out",),
)
case(
    "simulate-out-no-parent",
    ["simulate", "{d}/s.toml", "--out", "{d}/no/such/o.csv"],
    files=good,
    expect=("--out",),
)
case(
    "simulate-out-parent-is-file",
    ["simulate", "{d}/s.toml", "--out", "{d}/f/o.csv"],
    files={**good, "f": "x"},
    expect=("--out",),
)
case("simulate-out-missing", ["simulate", "{d}/s.toml"], files=good, expect=("--out",))
case("simulate-no-scenario", ["simulate", "--out", "{d}/o.csv"], expect=("scenario",), fresh=("o.csv",))
case(
    "simulate-unknown-flag",
    ["simulate", "{d}/s.toml", "--out", "{d}/o.csv", "--frobnicate"],
    files=good,
    expect=("--frobnicate",),
    fresh=("o.csv",),
)
case("no-command", [], expect=("command",))
case("unknown-command", ["frobnicate"], expect=("frobnicate",))

# --- run
case(
    "run-missing-file",
    ["run", "{d}/nope.toml", "--out", "{d}/r", "--backend", "pymunk"],
    expect=("nope.toml",),
    fresh=("r",),
)
case(
    "run-bad-scenario",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--backend", "pymunk"],
    files={"s.toml": dumps(edit("plane.mu", -1.0))},
    expect=("s.toml", "plane.mu"),
    fresh=("r",),
)
case(
    "run-backend-unknown",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--backend", "havok"],
    files=good,
    expect=("havok",),
    fresh=("r",),
)
case(
    "run-workers-zero",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--workers", "0"],
    files=good,
    expect=("--workers",),
    fresh=("r",),
)
case(
    "run-workers-negative",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--workers", "-2"],
    files=good,
    expect=("--workers",),
    fresh=("r",),
)
case(
    "run-workers-string",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--workers", "many"],
    files=good,
    expect=("--workers",),
    fresh=("r",),
)
case(
    "run-out-is-file",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--backend", "pymunk"],
    files={**good, "r": "x"},
    expect=("--out",),
    kept=("r",),
)
case(
    "run-scheduler-bad",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--scheduler", "nowhere"],
    files=good,
    expect=("--scheduler",),
    fresh=("r",),
)
case(
    "run-scheduler-closed-port",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--scheduler", "tcp://127.0.0.1:1"],
    files=good,
    expect=("--scheduler",),
    fresh=("r",),
)
case(
    "run-scheduler-port-huge",
    ["run", "{d}/s.toml", "--out", "{d}/r", "--scheduler", "tcp://127.0.0.1:99999"],
    files=good,
    expect=("--scheduler",),
    fresh=("r",),
)
case(
    "run-scenario-folder",
    ["run", "{d}/sc", "--out", "{d}/r", "--backend", "pymunk"],
    files={"sc": _folder("sc")},
    expect=("sc",),
    fresh=("r",),
)
case(
    "run-duplicate-names",
    ["run", "{d}/a.toml", "{d}/b.toml", "--out", "{d}/r", "--backend", "pymunk"],
    files={"a.toml": dumps(base()), "b.toml": dumps(edit("start.s0", 0.06))},
    expect=("b.toml", "name"),
    fresh=("r",),
)
# --- regress
case("regress-missing-target", ["regress", "{d}/nope.toml", "--backend", "pymunk"], expect=("nope.toml",))
case(
    "regress-folder-not-run",
    ["regress", "{d}/e", "--backend", "pymunk"],
    files={"e": _folder("e")},
    expect=("e",),
)
case("regress-metrics-garbage", ["regress", "{d}/m.csv"], files={"m.csv": "a,b\n1,2\n"}, expect=("m.csv",))
case(
    "regress-metrics-binary",
    ["regress", "{d}/m.csv"],
    files={"m.csv": bytes(range(256)) * 4},
    expect=("m.csv",),
)
case("regress-metrics-empty", ["regress", "{d}/m.csv"], files={"m.csv": ""}, expect=("m.csv",))
case(
    "regress-bad-scenario",
    ["regress", "{d}/s.toml", "--backend", "pymunk"],
    files={"s.toml": dumps(edit("output.dt", 0.0))},
    expect=("s.toml", "output.dt"),
)
case("regress-drift-negative", ["regress", "{d}/s.toml", "--drift", "-1"], files=good, expect=("--drift",))
case("regress-drift-nan", ["regress", "{d}/s.toml", "--drift", "nan"], files=good, expect=("--drift",))
case(
    "regress-update-no-baseline",
    ["regress", "{d}/s.toml", "--update-baseline"],
    files=good,
    expect=("--baseline",),
)
case(
    "regress-junit-folder",
    ["regress", "{d}/s.toml", "--junit", "{d}/j"],
    files={**good, "j": _folder("j")},
    expect=("--junit",),
)
case(
    "regress-baseline-missing",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files=good,
    expect=("b.json",),
)
case(
    "regress-baseline-garbage",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files={**good, "b.json": "{not json"},
    expect=("b.json",),
)
case(
    "regress-baseline-list",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files={**good, "b.json": '{"metrics": []}'},
    expect=("b.json",),
)
case(
    "regress-baseline-bad-value",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files={**good, "b.json": '{"metrics": {"audit/0/pymunk": {"u_max_deg": "big"}}}'},
    expect=("b.json",),
)
case(
    "regress-baseline-entry-not-table",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files={**good, "b.json": '{"metrics": {"audit/0/pymunk": 3}}'},
    expect=("b.json", "metrics.audit/0/pymunk"),
)
case(
    "regress-baseline-not-utf8",
    ["regress", "{d}/s.toml", "--backend", "pymunk", "--baseline", "{d}/b.json"],
    files={**good, "b.json": b"\xff\xfe{}"},
    expect=("b.json",),
)
case(
    "regress-not-gated-missing",
    ["regress", "{d}/s.toml", "--not-gated", "{d}/ng.toml"],
    files=good,
    expect=("ng.toml",),
)
case(
    "regress-not-gated-malformed",
    ["regress", "{d}/s.toml", "--not-gated", "{d}/ng.toml"],
    files={**good, "ng.toml": "[[not_gated]\n"},
    expect=("ng.toml",),
)
case(
    "regress-not-gated-unknown-key",
    ["regress", "{d}/s.toml", "--not-gated", "{d}/ng.toml"],
    files={
        **good,
        "ng.toml": '[[not_gated]]\nscenario = "a"\nbackend = "pymunk"\nreason = "r"\ncolour = 1\n',
    },
    expect=("ng.toml", "colour"),
)
case(
    "regress-not-gated-unknown-backend",
    ["regress", "{d}/s.toml", "--not-gated", "{d}/ng.toml"],
    files={**good, "ng.toml": '[[not_gated]]\nscenario = "a"\nbackend = "havok"\nreason = "r"\n'},
    expect=("ng.toml", "havok"),
)
case("regress-workers-zero", ["regress", "{d}/s.toml", "--workers", "0"], files=good, expect=("--workers",))

# --- sense
S = ["sense", "{d}/s.toml"]
case("sense-no-contact", S, files=good, expect=("--contact",))
case("sense-contact-bad", [*S, "--contact", "abc"], files=good, expect=("--contact",))
case("sense-contact-three-parts", [*S, "--contact", "1:2:3"], files=good, expect=("--contact",))
case("sense-contact-nan", [*S, "--contact", "nan:90"], files=good, expect=("--contact",))
case("sense-contact-inf-u", [*S, "--contact", "0.01:inf"], files=good, expect=("--contact",))
case("sense-contact-negative-time", [*S, "--contact", "-1:90"], files=good, expect=("--contact",))
case("sense-contact-after-push", [*S, "--contact", "5:90"], files=good, expect=("--contact",))
case(
    "sense-contact-not-increasing",
    [*S, "--contact", "0.02:90", "--contact", "0.01:90"],
    files=good,
    expect=("--contact",),
)
case("sense-contact-empty", [*S, "--contact", ""], files=good, expect=("--contact",))
case(
    "sense-tolerance-zero",
    [*S, "--contact", "0.01:90", "--tolerance", "0"],
    files=good,
    expect=("--tolerance",),
)
case(
    "sense-tolerance-negative",
    [*S, "--contact", "0.01:90", "--tolerance", "-1"],
    files=good,
    expect=("--tolerance",),
)
case(
    "sense-tolerance-nan",
    [*S, "--contact", "0.01:90", "--tolerance", "nan"],
    files=good,
    expect=("--tolerance",),
)
case(
    "sense-bad-scenario",
    [*S, "--contact", "0.01:90"],
    files={"s.toml": dumps(edit("plane.g", 0.0))},
    expect=("s.toml", "plane.g"),
)
TRACE = "t,u\n0.01,90.0\n0.02,90.1\n"
case("sense-trace-missing", [*S, "--trace", "{d}/t.csv"], files=good, expect=("t.csv",))
case("sense-trace-folder", [*S, "--trace", "{d}/t"], files={**good, "t": _folder("t")}, expect=("t",))
case("sense-trace-empty-file", [*S, "--trace", "{d}/t.csv"], files={**good, "t.csv": ""}, expect=("t.csv",))
case(
    "sense-trace-header-only",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": "t,u\n"},
    expect=("t.csv",),
)
case(
    "sense-trace-no-u",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": "t,v\n0.01,1\n"},
    expect=("t.csv", "u"),
)
case(
    "sense-trace-string-value",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": "t,u\n0.01,abc\n"},
    expect=("t.csv", "u"),
)
case(
    "sense-trace-binary",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": bytes(range(256)) * 4},
    expect=("t.csv",),
)
case(
    "sense-trace-decreasing",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": "t,u\n0.02,90\n0.01,90\n"},
    expect=("t.csv",),
)
case(
    "sense-trace-after-push",
    [*S, "--trace", "{d}/t.csv"],
    files={**good, "t.csv": "t,u\n0.01,90\n9.0,90\n"},
    expect=("t.csv",),
)
case(
    "sense-trace-and-contact",
    [*S, "--trace", "{d}/t.csv", "--contact", "0.01:90"],
    files={**good, "t.csv": TRACE},
    expect=("--trace",),
)
for label, v in (("zero", "0"), ("negative", "-1"), ("nan", "nan"), ("inf", "inf"), ("string", "big")):
    case(
        f"sense-sigma-{label}",
        [*S, "--trace", "{d}/t.csv", "--sigma", v],
        files={**good, "t.csv": TRACE},
        expect=("--sigma",),
    )
case(
    "sense-estimate-unknown",
    [*S, "--trace", "{d}/t.csv", "--estimate", "g"],
    files={**good, "t.csv": TRACE},
    expect=("--estimate",),
)
case(
    "sense-estimate-bad-range",
    [*S, "--trace", "{d}/t.csv", "--estimate", "mu=0.5:0.1"],
    files={**good, "t.csv": TRACE},
    expect=("--estimate",),
)
case(
    "sense-estimate-range-text",
    [*S, "--trace", "{d}/t.csv", "--estimate", "mu=a:b"],
    files={**good, "t.csv": TRACE},
    expect=("--estimate",),
)
case(
    "sense-estimate-two",
    [*S, "--trace", "{d}/t.csv", "--estimate", "mu", "--estimate", "contact.mu"],
    files={**good, "t.csv": TRACE},
    expect=("--estimate",),
)
case(
    "sense-estimate-without-trace",
    [*S, "--contact", "0.01:90", "--estimate", "mu"],
    files=good,
    expect=("--estimate",),
)
case(
    "sense-tolerance-with-trace",
    [*S, "--trace", "{d}/t.csv", "--tolerance", "0.1"],
    files={**good, "t.csv": TRACE},
    expect=("--tolerance",),
)
case(
    "sense-sigma-without-trace", [*S, "--contact", "0.01:90", "--sigma", "1"], files=good, expect=("--sigma",)
)

# --- table1
case(
    "table1-tests-bad",
    ["table1", "--out", "{d}/t", "--tests", "ellipse-ellipse=0"],
    expect=("--tests",),
    fresh=("t",),
)
case(
    "table1-tests-row-unknown",
    ["table1", "--out", "{d}/t", "--tests", "square-square=3"],
    expect=("--tests",),
    fresh=("t",),
)
case(
    "table1-tests-no-equals",
    ["table1", "--out", "{d}/t", "--tests", "ellipse-ellipse"],
    expect=("--tests",),
    fresh=("t",),
)
case(
    "table1-tests-negative",
    ["table1", "--out", "{d}/t", "--tests", "ellipse-ellipse=-3"],
    expect=("--tests",),
    fresh=("t",),
)
case("table1-seed-negative", ["table1", "--out", "{d}/t", "--seed", "-1"], expect=("--seed",), fresh=("t",))
case("table1-seed-float", ["table1", "--out", "{d}/t", "--seed", "1.5"], expect=("--seed",), fresh=("t",))
case(
    "table1-workers-zero", ["table1", "--out", "{d}/t", "--workers", "0"], expect=("--workers",), fresh=("t",)
)
case(
    "table1-out-is-file",
    ["table1", "--out", "{d}/t", "--tests", "ellipse-ellipse=1"],
    files={"t": "x"},
    expect=("--out",),
    kept=("t",),
)

# --- experiment
case(
    "experiment-scenario-missing",
    ["experiment", "--out", "{d}/e", "--scenario", "{d}/nope.toml", "--backend", "analytic"],
    expect=("nope.toml",),
    fresh=("e",),
)
case(
    "experiment-scenario-bad",
    ["experiment", "--out", "{d}/e", "--scenario", "{d}/s.toml", "--backend", "analytic"],
    files={"s.toml": dumps(edit("plane.mu", "x"))},
    expect=("s.toml", "plane.mu"),
    fresh=("e",),
)
case(
    "experiment-backend-unknown",
    ["experiment", "--out", "{d}/e", "--backend", "havok"],
    expect=("havok",),
    fresh=("e",),
)
case(
    "experiment-sigma-negative",
    ["experiment", "--out", "{d}/e", "--sigma", "-1"],
    expect=("--sigma",),
    fresh=("e",),
)
case(
    "experiment-sigma-nan",
    ["experiment", "--out", "{d}/e", "--sigma", "nan"],
    expect=("--sigma",),
    fresh=("e",),
)
case(
    "experiment-samples-zero",
    ["experiment", "--out", "{d}/e", "--samples", "0"],
    expect=("--samples",),
    fresh=("e",),
)
case(
    "experiment-seed-string",
    ["experiment", "--out", "{d}/e", "--seed", "x"],
    expect=("--seed",),
    fresh=("e",),
)
case(
    "experiment-workers-negative",
    ["experiment", "--out", "{d}/e", "--workers", "-1"],
    expect=("--workers",),
    fresh=("e",),
)
case(
    "experiment-out-is-file",
    ["experiment", "--out", "{d}/e", "--backend", "analytic", "--samples", "1"],
    files={"e": "x"},
    expect=("--out",),
    kept=("e",),
)

# --- converge
case(
    "converge-engine-unknown",
    ["converge", "--out", "{d}/c", "--engine", "havok", "--quick"],
    expect=("havok",),
    fresh=("c",),
)
case(
    "converge-engine-analytic",
    ["converge", "--out", "{d}/c", "--engine", "analytic", "--quick"],
    expect=("analytic",),
    fresh=("c",),
)
case(
    "converge-recipe-unknown",
    ["converge", "--out", "{d}/c", "--engine", "pymunk", "--recipe", "magic", "--quick"],
    expect=("--recipe", "magic"),
    fresh=("c",),
)
case(
    "converge-workers-zero",
    ["converge", "--out", "{d}/c", "--workers", "0"],
    expect=("--workers",),
    fresh=("c",),
)
case(
    "converge-out-is-file",
    ["converge", "--out", "{d}/c", "--engine", "pymunk", "--quick"],
    files={"c": "x"},
    expect=("--out",),
    kept=("c",),
)

# --- assumptions
case(
    "assumptions-scenario-missing",
    ["assumptions", "--out", "{d}/a", "--scenario", "{d}/nope.toml"],
    expect=("nope.toml",),
    fresh=("a",),
)
case(
    "assumptions-scenario-bad",
    ["assumptions", "--out", "{d}/a", "--scenario", "{d}/s.toml"],
    files={"s.toml": dumps(edit("finger.radius", 0.0))},
    expect=("s.toml", "finger.radius"),
    fresh=("a",),
)
case(
    "assumptions-samples-zero",
    ["assumptions", "--out", "{d}/a", "--samples", "0"],
    expect=("--samples",),
    fresh=("a",),
)
case(
    "assumptions-samples-negative",
    ["assumptions", "--out", "{d}/a", "--samples", "-5"],
    expect=("--samples",),
    fresh=("a",),
)
case(
    "assumptions-sigma-inf",
    ["assumptions", "--out", "{d}/a", "--sigma", "inf"],
    expect=("--sigma",),
    fresh=("a",),
)
case(
    "assumptions-out-is-file",
    ["assumptions", "--out", "{d}/a", "--samples", "1"],
    files={"a": "x"},
    expect=("--out",),
    kept=("a",),
)

# --- scorecard
case(
    "scorecard-engine-unknown",
    ["scorecard", "--out", "{d}/s", "--engine", "havok", "--quick"],
    expect=("havok",),
    fresh=("s",),
)
case(
    "scorecard-default-samples-bad",
    ["scorecard", "--out", "{d}/s", "--default-samples", "pymunk=0", "--quick"],
    expect=("--default-samples",),
    fresh=("s",),
)
case(
    "scorecard-default-samples-engine",
    ["scorecard", "--out", "{d}/s", "--default-samples", "havok=2", "--quick"],
    expect=("--default-samples", "havok"),
    fresh=("s",),
)
case(
    "scorecard-recipe-samples-zero",
    ["scorecard", "--out", "{d}/s", "--recipe-samples", "0"],
    expect=("--recipe-samples",),
    fresh=("s",),
)
case(
    "scorecard-recipe-samples-for-bad",
    ["scorecard", "--out", "{d}/s", "--recipe-samples-for", "mujoco", "--quick"],
    expect=("--recipe-samples-for",),
    fresh=("s",),
)
case(
    "scorecard-docs-missing",
    ["scorecard", "--out", "{d}/s", "--docs", "{d}/nope.md", "--quick", "--engine", "pymunk"],
    expect=("nope.md",),
    fresh=("s",),
)
case(
    "scorecard-docs-no-block",
    ["scorecard", "--out", "{d}/s", "--docs", "{d}/d.md", "--quick", "--engine", "pymunk"],
    files={"d.md": "# nothing here\n"},
    expect=("d.md",),
    fresh=("s",),
    kept=("d.md",),
)
case(
    "scorecard-out-is-file",
    ["scorecard", "--out", "{d}/s", "--quick", "--engine", "pymunk"],
    files={"s": "x"},
    expect=("--out",),
    kept=("s",),
)
case(
    "scorecard-workers-zero",
    ["scorecard", "--out", "{d}/s", "--workers", "0"],
    expect=("--workers",),
    fresh=("s",),
)

# --- more paths and flags
case("run-no-scenario", ["run", "--out", "{d}/r"], expect=("scenarios",), fresh=("r",))
case(
    "regress-junit-no-folder",
    ["regress", "{d}/s.toml", "--junit", "{d}/no/j.xml"],
    files=good,
    expect=("--junit",),
)
case(
    "regress-update-baseline-no-folder",
    ["regress", "{d}/s.toml", "--update-baseline", "--baseline", "{d}/no/b.json"],
    files=good,
    expect=("--baseline",),
)
case(
    "experiment-scenario-folder",
    ["experiment", "--out", "{d}/e", "--scenario", "{d}/sc", "--backend", "analytic"],
    files={"sc": _folder("sc")},
    expect=("sc",),
    fresh=("e",),
)
case(
    "scorecard-cache-is-file",
    ["scorecard", "--out", "{d}/s", "--cache", "{d}/c", "--quick", "--engine", "pymunk"],
    files={"c": "x"},
    expect=("c",),
    fresh=("s",),
    kept=("c",),
)
sim(
    "unsupported-ellipse-finger-on-bullet",
    edit("finger", {"shape": "ellipse", "semi_axes": [0.02, 0.01]}),
    ("backends.bullet",),
    "--backend",
    "bullet",
)
sim(
    "sweep-finger-radius-on-ellipse-finger",
    edit(
        "sweep",
        {"parameter": "finger.radius", "values": [0.01]},
        edit("finger", {"shape": "ellipse", "semi_axes": [0.02, 0.01]}),
    ),
    ("sweep.parameter",),
)
case(
    "sense-contact-duplicate-time",
    [*S, "--contact", "0.01:90", "--contact", "0.01:90"],
    files=good,
    expect=("--contact",),
)
case("backends-json-extra", ["backends", "--json", "extra"], expect=("extra",))

# --- the commands without inputs
case("backends-extra-arg", ["backends", "extra"], expect=("extra",))
case("example-extra-flag", ["example", "--out", "x"], expect=("--out",))
case("warmup-extra-arg", ["warmup", "now"], expect=("now",))


# --------------------------------------------------------------------------------------
# running


@dataclass
class Result:
    case: Case
    code: int | None
    lines: list[str]
    problems: list[str]
    seconds: float

    @property
    def ok(self) -> bool:
        return not self.problems


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))


def _snapshot(p: Path) -> bytes | None:
    return p.read_bytes() if p.is_file() else None


def run_case(c: Case) -> Result:
    d = Path(tempfile.mkdtemp(prefix="pp-audit-"))
    try:
        for name, content in c.files.items():
            if callable(content):
                content(d)
            elif isinstance(content, bytes):
                (d / name).write_bytes(content)
            else:
                (d / name).write_text(content, encoding="utf-8")
        before = {k: _snapshot(d / k) for k in c.kept}
        argv = [a.replace("{d}", str(d)) for a in c.argv]
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                [PUSHPOSE, *argv],
                capture_output=True,
                text=True,
                errors="replace",
                timeout=c.timeout,
                cwd=d,
                preexec_fn=_limit if c.limit_memory else None,
                env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
            )
            code, stderr = proc.returncode, proc.stderr
        except subprocess.TimeoutExpired as exc:
            code = None
            stderr = (
                exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else exc.stderr or ""
            )
        seconds = time.perf_counter() - t0
        lines = [ln for ln in stderr.splitlines() if ln.strip()]
        problems = []
        if code is None:
            problems.append(f"timed out after {c.timeout:g} s")
        elif code != 2:
            problems.append(f"exit {code}")
        if any(ln.startswith("Traceback") for ln in lines):
            problems.append(f"traceback ending {_strip_tmp(lines[-1].strip())!r}")
        elif len(lines) != 1:
            problems.append(f"{len(lines)} stderr lines")
        first = lines[0] if lines else ""
        missing = [s for s in c.expect if s not in first]
        if missing and lines:
            problems.append("does not name " + ", ".join(repr(s) for s in missing))
        for name in c.fresh:
            p = d / name
            if p.exists() and not (p.is_dir() and not any(p.iterdir())):
                problems.append(f"left {name}")
        for name, old in before.items():
            if _snapshot(d / name) != old:
                problems.append(f"changed {name}")
        stray = [
            p.name for p in d.iterdir() if p.name.startswith(".") and p.name.endswith((".tmp", ".probe"))
        ]
        if stray:
            problems.append(f"left temporary {stray[0]}")
        return Result(c, code, lines, problems, seconds)
    finally:
        for p in d.rglob("*"):
            with contextlib.suppress(OSError):
                p.chmod(0o700)
        shutil.rmtree(d, ignore_errors=True)


def _shorten(argv: list[str]) -> str:
    return "pushpose " + " ".join(a.replace("{d}/", "") if a else "''" for a in argv)


def table(results: list[Result]) -> str:
    bad = [r for r in results if not r.ok]
    head = [
        "# pushpose bad-input audit (reports/audit/bad_input_audit.py)",
        f"# {len(results)} cases, {len(results) - len(bad)} as the rule asks "
        "(exit 2, one stderr line naming the file/key or flag, nothing written), "
        f"{len(bad)} not",
        "# columns: verdict | case | exit | seconds | first stderr line | command "
        "(files named relative to the case's temporary folder) | problems",
        "",
    ]
    rows = []
    for r in results:
        first = r.lines[0] if r.lines else ""
        first = first.replace(str(Path(tempfile.gettempdir())), "$TMP")
        first = _strip_tmp(first)
        verdict = "ok " if r.ok else "BAD"
        code = "timeout" if r.code is None else str(r.code)
        rows.append(
            f"{verdict} | {r.case.id} | {code} | {r.seconds:.1f} | {first} | {_shorten(r.case.argv)}"
            + (f" | {'; '.join(r.problems)}" if r.problems else "")
        )
    return "\n".join(head + rows) + "\n"


def _strip_tmp(text: str) -> str:
    import re

    text = text.replace(str(Path(tempfile.gettempdir())), "$TMP")
    return re.sub(r"\$TMP/pp-audit-[^/\s]+/?", "", text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "reports" / "audit" / "bad-input.txt"))
    ap.add_argument(
        "-k", default=None, help="run only the cases whose id contains one of these (comma-separated)"
    )
    ap.add_argument("--list", action="store_true", help="list the case ids and exit")
    ap.add_argument(
        "--show", action="store_true", help="print the whole stderr of every case not as the rule asks"
    )
    args = ap.parse_args(argv)
    keys = args.k.split(",") if args.k else None
    cases = [c for c in CASES if keys is None or any(k in c.id for k in keys)]
    ids = [c.id for c in CASES]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    assert not dup, f"case ids must be unique: {dup}"
    if args.list:
        print("\n".join(c.id for c in cases))
        return 0
    results = []
    for i, c in enumerate(cases):
        r = run_case(c)
        results.append(r)
        mark = "ok " if r.ok else "BAD"
        print(f"[{i + 1}/{len(cases)}] {mark} {c.id} ({r.seconds:.1f} s) {'; '.join(r.problems)}", flush=True)
        if args.show and not r.ok:
            print("\n".join("    " + _strip_tmp(ln) for ln in r.lines[-8:]), flush=True)
    text = table(results)
    tmp = Path(args.out).with_suffix(".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, args.out)
    bad = sum(not r.ok for r in results)
    print(f"{len(results)} cases, {bad} not as the rule asks -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
