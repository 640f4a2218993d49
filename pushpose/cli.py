"""The ``pushpose`` command line.

Exit status: 0 on success; 2 for a bad scenario, command line or environment (unknown or
unavailable backend, unwritable output), with a one-line message; 1 when a backend fails
on a valid scenario.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import re
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import BrokenExecutor
from pathlib import Path

from pushpose.errors import BackendError, BackendUnavailable, ScenarioError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the contract's exit-2 message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ScenarioError(message, key=self.prog)


def _number(text: str, *, kind: type = float, minimum: float | None = None, strict: bool = False):
    """argparse ``type``: a finite number of ``kind``, >= ``minimum`` (> with ``strict``)."""
    try:
        value = kind(text)
    except ValueError:
        what = "a whole number" if kind is int else "a number"
        raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {minimum:g}, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    return _number(text, kind=int, minimum=1)


def _nonnegative_int(text: str) -> int:
    return _number(text, kind=int, minimum=0)


def _positive_float(text: str) -> float:
    return _number(text, minimum=0.0, strict=True)


def _nonnegative_float(text: str) -> float:
    return _number(text, minimum=0.0)


#: Options whose value may start with '-' (a negative number, or T:U with a negative T):
#: argparse would take such a value for an option; they are joined as ``--opt=value``.
_NEGATIVE_VALUE_OPTIONS = ("--contact", "--sigma", "--tolerance", "--drift", "--seed")
_NEGATIVE_VALUE = re.compile(r"^-[0-9.]")


def _join_negative_values(argv: Sequence[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in _NEGATIVE_VALUE_OPTIONS and i + 1 < len(argv) and _NEGATIVE_VALUE.match(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _check_writable_file(path: Path, key: str = "--out") -> None:
    """Refuse an output file that is a folder, or whose folder is missing or not writable
    (probed by creating and removing a temporary file there)."""
    if path.is_dir():
        raise ScenarioError("is a folder: give a file name", file=str(path), key=key)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ScenarioError("output folder does not exist", file=str(path), key=key)
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=parent)
    except OSError as exc:
        raise ScenarioError(
            f"output folder is not writable ({exc.strerror or exc})", file=str(path), key=key
        ) from None
    os.close(fd)
    os.unlink(probe)


def _check_folder(path: Path, key: str = "--out") -> None:
    """Refuse an output folder that is an existing file (before anything is printed or run;
    the study creates the folder itself)."""
    if path.exists() and not path.is_dir():
        raise ScenarioError("is a file: give a folder", file=str(path), key=key)


def _check_scheduler(address: str, timeout_s: float = 3.0) -> None:
    """Fail fast (ScenarioError naming --scheduler) when nothing listens at a Dask scheduler
    address ``[tcp://]HOST:PORT``; Dask itself would retry for 30 s before failing."""
    import socket

    text = address.split("://", 1)[1] if "://" in address else address
    host, sep, port = text.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit():
        raise ScenarioError(f"{address!r} is not a scheduler address [tcp://]HOST:PORT", key="--scheduler")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except (OSError, OverflowError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise ScenarioError(
            f"no Dask scheduler reachable at {address} ({reason})", key="--scheduler"
        ) from None


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pushpose.registry import make_backend
    from pushpose.scenario import load_scenario

    out = Path(args.out)
    _check_writable_file(out)
    scenario = load_scenario(args.scenario)
    t0 = time.perf_counter()
    backend = make_backend(args.backend)
    _start_up(backend, scenario)
    startup = time.perf_counter() - t0
    traj = backend.run(scenario)
    try:
        traj.to_csv(out)
    except OSError as exc:
        raise ScenarioError(f"cannot write: {exc.strerror or exc}", file=str(out), key="--out") from None
    if not args.quiet:
        if scenario.sweep is not None:
            print(
                f"{scenario.name}: simulate ran the file's own values and ignored its [sweep] of "
                f"{scenario.sweep.parameter} ({scenario.n_samples} samples; `pushpose run` runs them)",
                file=sys.stderr,
            )
        lost = [e for e in traj.events if e.kind in ("contact_lost", "recontact", "off_finger_end")]
        note = f", {lost[0].kind} at t = {lost[0].t:.4g} s" if lost else ""
        print(
            f"{scenario.name}: {len(traj)} rows on '{args.backend}', "
            f"push {traj.meta['wall_time_s'] * 1e3:.1f} ms (start-up before it {startup:.2f} s: "
            f"imports, compiled-model load){note} -> {out}",
            file=sys.stderr,
        )
    return 0


def _start_up(backend, scenario) -> None:
    """Run a two-row push of ``scenario`` so imports, numba's cache load and first-call costs
    are paid before the timed push (the push time then is the push's own). Any failure is
    left to the real push to report."""
    from pushpose.scenario import MotionSegment

    seg = scenario.motion[0]
    short = MotionSegment(duration=min(seg.duration, 2 * scenario.output_dt), acceleration=seg.acceleration)
    with contextlib.suppress(Exception):  # the real push reports it (a start-up push is no result)
        backend.run(dataclasses.replace(scenario, motion=(short,), sweep=None))


def _cmd_backends(args: argparse.Namespace) -> int:
    from pushpose.registry import list_backends

    infos = list_backends()
    if args.json:
        print(json.dumps([info.__dict__ for info in infos], indent=2, default=str))
        return 0
    for info in infos:
        state = f"available  {info.version}" if info.available else "UNAVAILABLE"
        print(f"{info.name:<10} {state}  ({info.origin}: {info.target})")
        if not info.available:
            print(f"    {info.error}")
            continue
        for s in info.settings:
            unit = f" {s['unit']}" if s["unit"] else ""
            print(f"    {s['name']} = {s['default']!r}{unit}: {s['doc']}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from pushpose.studies.runner import run_scenarios

    t0 = time.perf_counter()
    res = run_scenarios(
        args.scenarios,
        args.backends,
        args.out,
        force=args.force,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.quiet,
        report=not args.no_report,
        command=" ".join(sys.argv),
    )
    m = res.metrics
    ok = int(m["within_tolerance"].sum()) if len(m) else 0
    failed = int((m["status"] != "ok").sum()) if len(m) else 0
    print(
        f"{res.computed} pushes computed, {res.reused} reused in {time.perf_counter() - t0:.1f} s; "
        f"{ok}/{len(m)} engine samples within tolerance, {failed} failed -> {res.out_dir}",
        file=sys.stderr,
    )
    return 0


def _cmd_regress(args: argparse.Namespace) -> int:
    import tempfile

    import pandas as pd

    from pushpose.studies.regress import (
        baseline_payload,
        check_baseline,
        check_gate,
        load_metrics,
        summary_lines,
        write_junit,
    )
    from pushpose.studies.runner import run_scenarios

    if args.update_baseline and not args.baseline:
        raise ScenarioError("--update-baseline needs --baseline FILE", key="--baseline")
    if args.junit:
        _check_writable_file(Path(args.junit), key="--junit")
    if args.update_baseline:
        _check_writable_file(Path(args.baseline), key="--baseline")
    elif args.baseline:
        from pushpose.studies.regress import read_baseline

        read_baseline(Path(args.baseline))  # a bad baseline is refused before any push
    not_gated = {}
    if args.not_gated:
        from pushpose.studies.not_gated import load_not_gated

        not_gated = load_not_gated(Path(args.not_gated))
    # run folders and metrics.csv files are read; scenario files are run
    is_metrics = [Path(t).is_dir() or t.endswith(".csv") for t in args.targets]
    files = [t for t, m in zip(args.targets, is_metrics, strict=True) if not m]
    dirs = [Path(t) for t, m in zip(args.targets, is_metrics, strict=True) if m]
    tables = [_checked_metrics(load_metrics(d), d) for d in dirs]
    executor = {"workers": args.workers, "scheduler": args.scheduler}
    if files:
        if args.out:
            res = run_scenarios(files, args.backends, args.out, progress=not args.quiet, **executor)
            tables.append(res.metrics)
        else:
            with tempfile.TemporaryDirectory(prefix="pushpose-regress-") as tmp:
                res = run_scenarios(
                    files, args.backends, tmp, progress=not args.quiet, report=False, **executor
                )
                tables.append(res.metrics)
    metrics = pd.concat(tables, ignore_index=True)
    if files:
        for name, backend, reason in res.skipped:  # said even with --quiet: not a pass
            print(f"NOT RUN {name} {backend}: {reason}")
    gate = check_gate(metrics, not_gated)
    ran_pairs = set(zip(metrics["scenario"], metrics["backend"], strict=True))
    for sc, b in not_gated:
        if (sc, b) not in ran_pairs:
            print(f"note --not-gated {args.not_gated}: {sc} on {b} has no sample in this run")
    failures = list(gate.failures)
    notes: list[str] = []
    if args.baseline and not args.update_baseline:
        more, notes = check_baseline(metrics, Path(args.baseline), args.drift)
        failures += more
    for f in failures:
        print(f.line())
    for n in notes:
        print(n)
    if args.junit:
        write_junit(Path(args.junit), metrics, failures, not_gated)
    if args.update_baseline:
        from pushpose.atomic import atomic_write_text

        atomic_write_text(
            Path(args.baseline), json.dumps(baseline_payload(metrics, args.drift), indent=1) + "\n"
        )
        print(f"baseline recorded: {args.baseline}")
    for line in summary_lines(gate, failures):
        print(line)
    return 1 if failures else 0


def _checked_metrics(table, path: Path):
    """A metrics table read from ``path``, refused (naming it) when a column the gate reads is missing."""
    from pushpose.studies.regress import GATED

    need = {
        "scenario",
        "sample",
        "backend",
        "sensitive",
        "status",
        *GATED,
        *GATED.values(),
    }
    missing = sorted(need - set(table.columns))
    if missing:
        raise ScenarioError(f"not a metrics table: missing column(s) {', '.join(missing)}", file=str(path))
    return table


def _parse_contact(text: str) -> tuple[float, float]:
    try:
        t, u = text.split(":")
        return float(t), float(u)
    except ValueError:
        raise ScenarioError(f"contact {text!r} is not T:U (two numbers)", key="--contact") from None


def _cmd_sense(args: argparse.Namespace) -> int:
    from pushpose.analytic.sensing import sense
    from pushpose.analytic.table import sense_with_table
    from pushpose.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    if args.trace is not None:
        return _sense_trace_cli(scenario, args)
    if not args.contact:
        raise ScenarioError("give --contact T:U (repeat) or --trace FILE.csv", key="--contact")
    for flag, value in (("--sigma", args.sigma), ("--estimate", args.estimate)):
        if value is not None:  # would be ignored: the contacts are sensed with --tolerance
            raise ScenarioError("works with --trace FILE.csv only, not with --contact", key=flag)
    contacts = [_parse_contact(c) for c in args.contact]
    fn = sense_with_table if args.table else sense
    result = fn(scenario, contacts, tolerance=args.tolerance)
    if args.json:
        print(json.dumps(result.as_dict()))
        return 0
    print(
        f"{result.status}: {len(result.candidates)} candidate pose(s) "
        f"(tolerance {result.tolerance:g}, {result.pushes} pushes)"
    )
    for c in result.candidates:
        print(
            f"  s0 = {c.s0:.6f} m  pose = ({c.x:.5f} m, {c.y:.5f} m, {c.theta:.3f} deg)  "
            f"residual {c.residual:.2e}"
        )
    return 0


def _sense_trace_cli(scenario, args: argparse.Namespace) -> int:
    """``sense --trace``: the maximum-likelihood s0 from a whole trace (pushpose.analytic.trace)."""
    from pushpose.analytic.trace import read_trace_csv, sense_trace, sense_trace_joint

    if args.contact:
        raise ScenarioError("give either --contact or --trace, not both", key="--trace")
    if args.tolerance is not None:  # would be ignored: a trace is weighed by --sigma
        raise ScenarioError("works with --contact only; a trace's noise is --sigma", key="--tolerance")
    t, u = read_trace_csv(args.trace)
    sigma = 0.5 if args.sigma is None else args.sigma
    if args.estimate:
        result = sense_trace_joint(
            scenario, t, u, sigma=sigma, estimate=args.estimate, trace_source=args.trace
        )
    else:
        result = sense_trace(scenario, t, u, sigma=sigma, trace_source=args.trace)
    if args.json:
        print(json.dumps(result.as_dict()))
        return 0
    print(
        f"{result.status}: {len(result.candidates)} candidate(s) from {result.readings} readings, "
        f"chi2 {result.chi2:.1f} (limit {result.chi2_limit:.1f})"
    )
    for c in result.candidates:
        extra = "".join(f"  {k} = {v:.4g}" for k, v in c.extra.items())
        print(
            f"  s0 = {c.s0:.6f} ± {c.s0_std:.2e} m  pose = ({c.x:.5f} m, {c.y:.5f} m, {c.theta:.3f} deg)  "
            f"log L {c.log_likelihood:.2f}{extra}"
        )
    return 0


def _cmd_table1(args: argparse.Namespace) -> int:
    from pushpose.analytic.generators import ROWS
    from pushpose.studies.table1 import run_table1

    counts = None
    if args.tests:
        counts = {}
        for item in args.tests:
            row, _, n = item.partition("=")
            if not n.isdigit() or int(n) < 1:
                raise ScenarioError(f"{item!r} is not ROW=N with N >= 1", key="--tests")
            if row not in ROWS:
                raise ScenarioError(f"unknown Table 1 row {row!r} (known: {', '.join(ROWS)})", key="--tests")
            counts[row] = int(n)
    _check_folder(Path(args.out))
    if not args.quiet:
        where = f"the Dask scheduler at {args.scheduler}" if args.scheduler else "local worker processes"
        print(f"table1: starting {where}", file=sys.stderr)
    t0 = time.perf_counter()
    table = run_table1(
        args.out,
        seed=args.seed,
        counts=counts,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=not args.quiet,
    )
    for _, r in table.iterrows():
        print(
            f"{r['type']:<17} {r['successes']:>5}/{r['tests']:<5} {100 * r['success_ratio']:5.1f} %  "
            f"(paper {100 * r['paper_success_ratio']:.1f} %)  {r['time_per_test_s']:.3f} s/test"
        )
    print(f"table1 written to {args.out} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from pushpose.studies.experiment import (
        DEFAULT_SCENARIOS,
        DEFAULT_SIGMAS_DEG,
        feasible_poses,
        run_experiment,
        summarize,
    )

    samples = args.samples
    if samples is not None and samples < 1:
        raise ScenarioError(f"--samples must be >= 1, got {samples}", key="--samples")
    if samples is None and args.quick:
        samples = 8
    t0 = time.perf_counter()
    df = run_experiment(
        args.out,
        scenarios=args.scenarios or DEFAULT_SCENARIOS,
        backends=args.backends,
        sigmas_deg=args.sigmas if args.sigmas is not None else DEFAULT_SIGMAS_DEG,
        samples=samples,
        seed=args.seed,
        progress=not args.quiet,
        workers=args.workers,
        scheduler=args.scheduler,
    )
    for _, r in summarize(df).iterrows():
        print(
            f"{r['scenario']:<18} {r['backend']:<9} sigma {r['sigma_deg']:4.2f} deg  "
            f"{r['success']:>3}/{r['samples']:<3} {100 * r['success_ratio']:5.1f} % success  "
            f"(ambiguous {r['ambiguous']}, wrong {r['wrong']}, not found {r['not_found']}, "
            f"no data {r['no_data']})"
        )
    if not args.no_feasible:
        poses = feasible_poses(
            args.out,
            backends=df.attrs["backends"],
            workers=args.workers,
            scheduler=args.scheduler,
        )
        for backend, g in poses.groupby("backend", sort=False):
            listed = ", ".join(f"{100 * v:.2f}" for v in g["s0"])
            print(f"feasible poses from u(T) alone, s0 = 11 cm, {backend}: {len(g)} (s0 = {listed} cm)")
    print(
        f"experiment: {df.attrs['pushes']} pushes ({df.attrs['pushes_computed']} computed) in "
        f"{time.perf_counter() - t0:.1f} s -> {args.out}",
        file=sys.stderr,
    )
    return 0


def _cmd_converge(args: argparse.Namespace) -> int:
    from pushpose.studies.convergence import QUICK, run_study

    options = dict(QUICK) if args.quick else {}
    t0 = time.perf_counter()
    df = run_study(
        args.out,
        engines=tuple(args.engines or ("pymunk", "mujoco")),
        recipes=args.recipes,
        progress=not args.quiet,
        workers=args.workers,
        scheduler=args.scheduler,
        **options,
    )
    out = Path(args.out)
    print((out / "convergence.md").read_text(encoding="utf-8"), end="")
    failed = int((df["status"] != "ok").sum())
    print(
        f"convergence study: {len(df)} rows, {failed} failed, in {time.perf_counter() - t0:.1f} s "
        f"-> {out / 'convergence.csv'}, .md, .png",
        file=sys.stderr,
    )
    return 0


def _cmd_assumptions(args: argparse.Namespace) -> int:
    from pushpose.scenarios import bundled_path
    from pushpose.studies.assumptions import run_assumption_costs

    if args.samples < 1:
        raise ScenarioError("must be >= 1", key="--samples")
    scenario = args.scenario or str(bundled_path("figure5-triangle.toml"))
    summary = run_assumption_costs(
        args.out,
        scenario=scenario,
        sigmas_deg=tuple(args.sigma or (0.0, 0.5)),
        samples=args.samples,
        progress=not args.quiet,
        workers=args.workers,
        scheduler=args.scheduler,
    )
    print(summary.to_string(index=False))
    return 0


def _engine_counts(items: Sequence[str] | None, key: str = "--default-samples") -> dict[str, int]:
    """``ENGINE=K`` items (K >= 1) as a mapping; a malformed one is a one-line error naming ``key``."""
    out: dict[str, int] = {}
    for item in items or ():
        name, _, n = item.partition("=")
        if not name or not n.isdigit() or int(n) < 1:
            raise ScenarioError(f"{item!r} is not ENGINE=K with K >= 1", key=key)
        out[name] = int(n)
    return out


def _cmd_scorecard(args: argparse.Namespace) -> int:
    from pushpose.studies.scorecard import run_scorecard

    doc = run_scorecard(
        args.out,
        engines=args.engines,
        quick=args.quick,
        cache=args.cache,
        docs=args.docs,
        recipe_samples=args.recipe_samples,
        default_samples=_engine_counts(args.default_samples),
        recipe_samples_by_engine=_engine_counts(args.recipe_samples_for, "--recipe-samples-for"),
        workers=args.workers,
        progress=not args.quiet,
        command=" ".join(["pushpose", *sys.argv[1:]]),
    )
    print(
        f"scorecard of {len(doc['rows'])} engine recipes in {doc['elapsed_s']:.0f} s -> {args.out}",
        file=sys.stderr,
    )
    return 0


def _cmd_warmup(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    print(
        "warmup: compiling the analytic model's kernels, or loading them from numba's disk cache",
        file=sys.stderr,
        flush=True,
    )
    from pushpose.analytic.warmup import warmup

    def report(what: str) -> None:
        print(f"  {time.perf_counter() - t0:6.1f} s  {what}", file=sys.stderr, flush=True)

    warmup(report)
    print(
        f"analytic model compiled or loaded from the cache in {time.perf_counter() - t0:.1f} s",
        file=sys.stderr,
    )
    return 0


def _cmd_example(args: argparse.Namespace) -> int:
    from importlib import resources

    print(resources.files("pushpose").joinpath("example_scenario.toml").read_text(encoding="utf-8"), end="")
    return 0


def _executor_flags(p: argparse.ArgumentParser, default_workers: str = "one per core") -> None:
    """--workers and --scheduler: where the jobs run (:mod:`pushpose.jobs`)."""
    p.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help=f"local worker processes (default: {default_workers})",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDR",
        help="run the jobs on the Dask cluster whose scheduler is at ADDR (tcp://HOST:PORT)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="pushpose", description="Validation harness for planar pushing physics.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("simulate", help="run one push on one backend and write its CSV")
    p.add_argument("scenario", help="scenario TOML file")
    p.add_argument("--backend", default="analytic", help="backend name (default: analytic)")
    p.add_argument("--out", required=True, help="output CSV file")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=_cmd_simulate)

    p = sub.add_parser("backends", help="list backends with availability, version and settings")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_backends)

    p = sub.add_parser("run", help="run scenarios on backends and write the comparison report")
    p.add_argument("scenarios", nargs="+", help="scenario TOML files")
    p.add_argument(
        "--backend", action="append", dest="backends", help="backend (repeat; default: all installed)"
    )
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="recompute samples finished by an earlier run")
    _executor_flags(p)
    p.add_argument("--no-report", action="store_true", help="write the tables only, not index.html")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("regress", help="check agreement against tolerances (and a baseline)")
    p.add_argument("targets", nargs="+", help="scenario TOML files to run, or finished run folders")
    p.add_argument(
        "--backend", action="append", dest="backends", help="backend (repeat; default: all installed)"
    )
    p.add_argument("--out", default=None, help="where to run scenario files (default: a temporary folder)")
    p.add_argument("--junit", default=None, help="write JUnit XML here")
    p.add_argument("--baseline", default=None, help="baseline JSON to compare the metrics with")
    p.add_argument("--update-baseline", action="store_true", help="record the metrics as the new baseline")
    p.add_argument(
        "--not-gated",
        default=None,
        metavar="FILE",
        help="TOML list of scenario/backend pairs run and reported but not held to their tolerance",
    )
    p.add_argument(
        "--drift", type=_nonnegative_float, default=0.5, help="allowed fractional growth over the baseline"
    )
    _executor_flags(p)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_regress)

    p = sub.add_parser("sense", help="find the initial poses consistent with sensed contacts")
    p.add_argument("scenario", help="scenario TOML file (start.s0 is ignored, start.u0 is the sensed u0)")
    p.add_argument(
        "--contact",
        action="append",
        metavar="T:U",
        help="a sensed contact: time (s) and u (deg, or m for a line); repeat in time order",
    )
    p.add_argument(
        "--trace",
        default=None,
        metavar="FILE.csv",
        help="a whole trace, columns t,u (s; deg, or m): the maximum-likelihood s0 (instead of --contact)",
    )
    p.add_argument(
        "--sigma", type=float, default=None, help="reading noise of --trace (deg, or m; default 0.5)"
    )
    p.add_argument(
        "--estimate",
        action="append",
        metavar="NAME[=LO:HI]",
        help="with --trace: estimate support (mu) or finger (contact.mu) friction jointly with s0",
    )
    p.add_argument(
        "--tolerance",
        type=_positive_float,
        default=None,
        help="noise tolerance on u (deg, or m; default 0.05 deg / 0.1 mm)",
    )
    p.add_argument("--table", action="store_true", help="answer from the precompiled (cached) table")
    p.add_argument("--json", action="store_true", help="print the contract's JSON object")
    p.set_defaults(func=_cmd_sense)

    p = sub.add_parser("table1", help="rerun the paper's Table 1 (sensing simulations) through Dask")
    p.add_argument("--out", default="reports/table1", help="output folder (default: reports/table1)")
    p.add_argument("--seed", type=_nonnegative_int, default=0, help="base seed (default 0)")
    p.add_argument(
        "--tests",
        action="append",
        metavar="ROW=N",
        help="run N tests of ROW instead of the paper's count (repeat; only the rows named)",
    )
    _executor_flags(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_table1)

    p = sub.add_parser(
        "experiment", help="sense poses from engine pushes with sensor noise (the robot experiment stand-in)"
    )
    p.add_argument("--out", required=True, help="output folder (pushes are kept there and reused)")
    p.add_argument(
        "--scenario",
        action="append",
        dest="scenarios",
        help="scenario file (repeat; default: the Figure 5 triangle and the hexagon)",
    )
    p.add_argument(
        "--backend",
        action="append",
        dest="backends",
        help="backend (repeat; default: analytic and every available engine, the others skipped)",
    )
    p.add_argument(
        "--sigma",
        action="append",
        dest="sigmas",
        type=_nonnegative_float,
        metavar="DEG",
        help="sensor noise sigma in deg (repeat; default 0, 0.5, 1, 2)",
    )
    p.add_argument(
        "--samples", type=_positive_int, default=None, help="s0 samples per scenario (default: all)"
    )
    p.add_argument("--quick", action="store_true", help="8 samples per scenario unless --samples is given")
    p.add_argument("--seed", type=_nonnegative_int, default=0, help="noise seed (default 0)")
    _executor_flags(p, "2")
    p.add_argument("--no-feasible", action="store_true", help="skip the feasible poses of s0 = 11 cm")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_experiment)

    p = sub.add_parser(
        "converge", help="convergence study: error against support points and time step, with wall time"
    )
    p.add_argument("--out", required=True, help="output folder (convergence.csv, .md, .png)")
    p.add_argument(
        "--engine", action="append", dest="engines", help="engine to study (repeat; default: pymunk, mujoco)"
    )
    p.add_argument(
        "--recipe",
        action="append",
        dest="recipes",
        help="support recipe to study (repeat; default: each engine's default and naive recipes)",
    )
    p.add_argument("--quick", action="store_true", help="one sample and fewer N and dt values (smoke run)")
    _executor_flags(p, "1, so the measured wall times do not share cores")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_converge)

    p = sub.add_parser(
        "assumptions",
        help="what the paper's assumptions (frictionless finger, uniform pressure) cost the sensing",
    )
    p.add_argument("--out", default="reports/assumptions", help="output folder")
    p.add_argument("--scenario", default=None, help="scenario (default: the bundled Figure 5 triangle)")
    p.add_argument("--samples", type=_positive_int, default=30, help="initial contacts around the boundary")
    p.add_argument(
        "--sigma",
        action="append",
        type=_nonnegative_float,
        help="sensor noise, deg (repeat; default 0 and 0.5)",
    )
    _executor_flags(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_assumptions)

    p = sub.add_parser(
        "scorecard", help="per engine and recipe: accuracy, convergence order, wall time, overhead"
    )
    p.add_argument("--out", required=True, help="output folder (scorecard.json, scorecard.md)")
    p.add_argument("--engine", action="append", dest="engines", help="engine to score (repeat; default: all)")
    p.add_argument("--quick", action="store_true", help="one sweep, three samples, short convergence (CI)")
    p.add_argument("--cache", default=None, help="where pushes are kept and reused (default: OUT/runs)")
    p.add_argument("--docs", default=None, help="Markdown file whose scorecard block to replace")
    p.add_argument(
        "--recipe-samples", type=_positive_int, default=None, help="samples per sweep for non-default recipes"
    )
    p.add_argument(
        "--default-samples",
        action="append",
        metavar="ENGINE=K",
        help="K evenly spaced samples per sweep for ENGINE's default recipe (repeat; default: every sample)",
    )
    p.add_argument(
        "--recipe-samples-for",
        action="append",
        metavar="ENGINE=K",
        help="K evenly spaced samples per sweep for ENGINE's other recipes "
        "(repeat; default: --recipe-samples)",
    )
    p.add_argument(
        "--workers", type=_positive_int, default=None, help="worker processes (default: one per core)"
    )
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_scorecard)

    p = sub.add_parser("warmup", help="compile the analytic model once (numba caches it on disk)")
    p.set_defaults(func=_cmd_warmup)

    p = sub.add_parser("example", help="print a commented example scenario")
    p.set_defaults(func=_cmd_example)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pushpose`` console command; returns the exit status."""
    from pushpose import progress

    try:
        parser = build_parser()
        args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else list(argv)))
        progress.set_enabled(not getattr(args, "quiet", False))
        if getattr(args, "scheduler", None):  # before any work: a one-line error within seconds
            from pushpose.jobs import check_scheduler

            _check_scheduler(args.scheduler)  # nothing listening: fails in 3 s
            check_scheduler(args.scheduler)  # a scheduler that answers, with a worker
        return int(args.func(args))
    except ScenarioError as exc:
        print(f"pushpose: error: {exc}", file=sys.stderr)
        return 2
    except BackendUnavailable as exc:
        print(f"pushpose: error: {exc}", file=sys.stderr)
        return 2
    except BackendError as exc:
        where = f" at t = {exc.t:.4g} s" if exc.t is not None else ""
        print(f"pushpose: backend failed ({exc.kind}){where}: {exc}", file=sys.stderr)
        return 1
    except BrokenExecutor as exc:  # a worker process died: an engine crashed, or it ran out of memory
        print(f"pushpose: a worker process died (an engine crash, or out of memory): {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # a file the command needed (not a scenario's key) could not be used
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"pushpose: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except ArithmeticError as exc:  # floating-point overflow, division by zero: a numerical failure
        print(f"pushpose: numerical failure ({type(exc).__name__}): {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pushpose: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
