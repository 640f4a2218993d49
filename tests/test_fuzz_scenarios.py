"""Property: whatever a scenario file says, ``simulate``, ``run`` and ``regress`` answer with
exit 0, 1 or 2, never a traceback, and after exit 1 or 2 leave no output file.

Hypothesis mutates the bundled scenario files (wrong types, missing and unknown keys, NaN and
infinities, negative, zero and huge numbers, non-convex and degenerate shapes, typo'd tables,
unknown backend settings, oversized sweeps) and runs the command line in-process through
:func:`pushpose.cli.main` with stderr captured. The examples are derandomized (the same cases
on every run, no example database) and their number fixed, so the test is deterministic.

The default test uses the analytic backend (milliseconds a push) and pymunk for
``simulate``; ``test_fuzz_every_backend`` (marked slow) adds MuJoCo and more examples.
Each bundled sweep is cut to its first three samples first, so a valid mutant runs quickly.
"""

from __future__ import annotations

import contextlib
import io
import math
import sys
import tempfile
import time
import tomllib
from pathlib import Path
from typing import Any

import pytest
from conftest import SCENARIOS

hypothesis = pytest.importorskip("hypothesis", reason="hypothesis is in the dev extras")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pushpose.cli import main  # noqa: E402

BUNDLED = sorted(SCENARIOS.glob("*.toml"))


# ---------------------------------------------------------------------------------------
# A small TOML writer (tomllib only reads): tables, arrays, inline tables in arrays, and
# the special floats nan / inf that TOML has.
# ---------------------------------------------------------------------------------------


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
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _key(k: str) -> str:
    return k if k and all(c.isalnum() or c in "-_" for c in k) else _value(k)


def to_toml(data: dict[str, Any], prefix: str = "") -> str:
    scalars = {k: v for k, v in data.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    out = [f"{_key(k)} = {_value(v)}" for k, v in scalars.items()]
    text = ""
    if prefix and (out or not tables):
        text += f"[{prefix}]\n"
    text += "".join(line + "\n" for line in out)
    for k, v in tables.items():
        text += "\n" + to_toml(v, f"{prefix}.{_key(k)}" if prefix else _key(k))
    return text


def _load(path: Path) -> dict[str, Any]:
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    sweep = data.get("sweep")
    if isinstance(sweep, dict):  # at most three samples, so a valid mutant runs quickly
        if "num" in sweep:
            sweep["num"] = min(int(sweep["num"]), 3)
        elif isinstance(sweep.get("values"), list):
            sweep["values"] = sweep["values"][:3]
    return data


BASES = {p.stem: _load(p) for p in BUNDLED}


def test_the_toml_writer_round_trips_every_bundled_file():
    for name, data in BASES.items():
        assert tomllib.loads(to_toml(data)) == data, name


# ---------------------------------------------------------------------------------------
# Mutations
# ---------------------------------------------------------------------------------------


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a value (table keys and list indices)."""
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out.append((*prefix, k))
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.append((*prefix, i))
            out.extend(_paths(v, (*prefix, i)))
    return out


def _parent(data: Any, path: tuple) -> Any:
    for p in path[:-1]:
        data = data[p]
    return data


BAD_NUMBERS = [math.nan, math.inf, -math.inf, -1.0, 0.0, -1e-300, 1e300, -1e300, 1e12, 1e-12, 7, -3]
BAD_VALUES = [*BAD_NUMBERS, "x", "", True, [], [1.0], [1.0, 2.0, 3.0], {}, {"a": 1}, [[0.0, 0.0]]]

SHAPES = {
    "non-convex": [[0.0, 0.0], [0.1, 0.0], [0.02, 0.02], [0.0, 0.1]],
    "collinear": [[0.0, 0.0], [0.05, 0.0], [0.1, 0.0]],
    "repeated vertex": [[0.0, 0.0], [0.1, 0.0], [0.1, 0.0], [0.03, 0.08]],
    "two vertices": [[0.0, 0.0], [0.1, 0.0]],
    "self-intersecting": [[0.0, 0.0], [0.1, 0.1], [0.1, 0.0], [0.0, 0.1]],
    "zero area": [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]],
    "huge": [[0.0, 0.0], [1e9, 0.0], [0.0, 1e9]],
    "tiny": [[0.0, 0.0], [1e-9, 0.0], [0.0, 1e-9]],
    "not pairs": [[0.0], [0.1, 0.0, 0.0], [0.03, 0.08]],
}

TYPO_TABLES = {
    "backends": "backends.mujuco",
    "tolerance": "tolerance.pymnuk",
    "object": "objekt",
    "plane": "plain",
    "motion": "motions",
    "sweep": "swep",
}


@st.composite
def mutation(draw, data: dict[str, Any]) -> str:
    """Apply one mutation to ``data`` in place; return what it did (for the failure report)."""
    kind = draw(
        st.sampled_from(
            [
                *["perturb"] * 6,
                "set",
                "set",
                "delete",
                "unknown key",
                "shape",
                "typo table",
                "backend setting",
                "sweep",
                "axes",
            ]
        )
    )
    paths = _paths(data)
    numbers = [p for p in paths if type(_parent(data, p)[p[-1]]) in (int, float)]
    if kind == "perturb" and numbers:  # often still valid: the runs behind exit 0 and 1 get reached
        path = draw(st.sampled_from(numbers))
        factor = draw(st.sampled_from([0.0, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3, -1.0]))
        parent = _parent(data, path)
        parent[path[-1]] = type(parent[path[-1]])(parent[path[-1]] * factor)
        return f"scale {path} by {factor}"
    if kind in ("set", "delete", "perturb") and paths:
        path = draw(st.sampled_from(paths))
        parent = _parent(data, path)
        if kind == "delete":
            if isinstance(parent, dict):
                del parent[path[-1]]
            else:
                parent.pop(path[-1])
            return f"delete {path}"
        if kind == "perturb":
            kind = "set"
        value = draw(st.sampled_from(BAD_VALUES))
        parent[path[-1]] = value
        return f"set {path} = {value!r}"
    if kind == "unknown key":
        tables = [(), *[p for p in paths if isinstance(_parent(data, p)[p[-1]], dict)]]
        path = draw(st.sampled_from(tables))
        target = _parent(data, (*path, None)) if path else data
        target["frobnicate"] = 1
        return f"unknown key in {path}"
    if kind == "shape":
        name = draw(st.sampled_from(sorted(SHAPES)))
        data.setdefault("object", {})["shape"] = "polygon"
        data["object"].pop("semi_axes", None)
        data["object"]["vertices"] = SHAPES[name]
        return f"{name} polygon"
    if kind == "axes":
        axes = draw(st.sampled_from([[0.0, 0.03], [-0.05, 0.03], [1e-12, 1e-12], [1e12, 0.03], [0.05]]))
        table = draw(st.sampled_from(["object", "finger"]))
        data.setdefault(table, {})["semi_axes"] = axes
        return f"{table}.semi_axes = {axes}"
    if kind == "typo table":
        table = draw(st.sampled_from(sorted(TYPO_TABLES)))
        typo = TYPO_TABLES[table]
        if "." in typo:
            outer, inner = typo.split(".")
            data.setdefault(outer, {})[inner] = {"u_max_deg": 1.0} if outer == "tolerance" else {}
        else:
            data[typo] = data.pop(table, {"a": 1})
        return f"typo table {typo}"
    if kind == "backend setting":
        backend = draw(st.sampled_from(["analytic", "pymunk", "mujoco"]))
        setting = draw(st.sampled_from(["foo", "support_points", "dt", "timestep", "reference_check"]))
        value = draw(st.sampled_from([1, -1, 0, 1e300, math.nan, "x", True]))
        data.setdefault("backends", {}).setdefault(backend, {})[setting] = value
        return f"backends.{backend}.{setting} = {value!r}"
    sweep = draw(
        st.sampled_from(
            [
                {"parameter": "start.s0", "start": 0.0, "stop": 0.1, "num": 100_000_000},
                {"parameter": "start.s0", "start": 0.0, "stop": 0.1, "num": 0},
                {"parameter": "start.s0", "values": []},
                {"parameter": "object.nothing", "values": [0.1]},
                {"parameter": "motion.duration", "values": [0.1]},
                {"parameter": "output.dt", "values": [1e-9]},
                {"parameter": "plane.mu", "values": [-1.0, 0.2]},
                {"parameter": "start.u0", "start": -1e300, "stop": 1e300, "num": 2},
            ]
        )
    )
    data["sweep"] = sweep
    return f"sweep {sweep}"


@st.composite
def case(draw, backends: tuple[str, ...]) -> tuple[str, str, list[str], str]:
    """(bundled file, mutated TOML text, what was done, command)."""
    import copy

    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    done = [draw(mutation(data)) for _ in range(draw(st.integers(1, 2)))]
    command = draw(st.sampled_from(["simulate", "run", "regress"]))
    backend = draw(st.sampled_from(backends)) if command == "simulate" else "analytic"
    return name, to_toml(data), done, f"{command}:{backend}"


def _files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.is_file())


def check_case(c: tuple[str, str, list[str], str], counts: dict[str, int]) -> None:
    name, text, done, command = c
    cmd, backend = command.split(":")
    with tempfile.TemporaryDirectory(prefix="pushpose-fuzz-") as tmp:
        tmp_path = Path(tmp)
        scenario = tmp_path / f"{name}.toml"
        scenario.write_text(text, encoding="utf-8")
        out = tmp_path / "out"
        args = {
            "simulate": ["simulate", str(scenario), "--backend", backend, "--out", str(out / "push.csv")],
            "run": ["run", str(scenario), "--backend", "analytic", "--out", str(out), "--workers", "1"],
            "regress": ["regress", str(scenario), "--backend", "analytic", "--workers", "1", "--quiet"],
        }[cmd]
        if cmd == "simulate":
            out.mkdir()
        if cmd == "run":
            args += ["--no-report", "--quiet"]
        err, stdout = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(stdout):
            code = main(args)
        message = err.getvalue()
        context = f"{name} {done} {cmd} {backend}: exit {code}: {message[-600:]}"
        assert code in (0, 1, 2), context
        assert "Traceback" not in message, context
        if code in (1, 2):
            lines = [line for line in message.splitlines() if line.strip()]
            if cmd != "regress" or code == 2:  # regress exit 1 is the gate's FAIL lines (on stdout)
                assert len(lines) == 1, context
            left = _files(out) if out.exists() else []
            assert left == [], context
            assert sorted(tmp_path.iterdir()) == sorted({scenario, out} & set(tmp_path.iterdir())), context
        counts[str(code)] = counts.get(str(code), 0) + 1


def _fuzz(backends: tuple[str, ...], examples: int) -> dict[str, int]:
    counts: dict[str, int] = {}

    @settings(
        max_examples=examples,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )
    @given(case(backends))
    def check(c):
        check_case(c, counts)

    t0 = time.perf_counter()
    check()
    seconds = time.perf_counter() - t0
    total = sum(counts.values())
    print(
        f"\nfuzz: {total} cases ({', '.join(f'exit {k}: {v}' for k, v in sorted(counts.items()))}) "
        f"in {seconds:.1f} s",
        file=sys.__stderr__,
    )
    return counts


#: Examples per run of the default test: each is one mutated file on one command.
EXAMPLES = 150


def test_fuzz_simulate_run_regress():
    counts = _fuzz(("analytic", "pymunk"), EXAMPLES)
    # the mutations must reach all three outcomes' code paths, or they test little
    assert counts.get("2", 0) > 0 and counts.get("0", 0) > 0, counts


@pytest.mark.slow  # 835 s in the measured suite (--durations at load ~22)
def test_fuzz_every_backend():
    counts = _fuzz(("analytic", "pymunk", "mujoco"), 4 * EXAMPLES)
    assert counts.get("2", 0) > 0 and counts.get("0", 0) > 0, counts
