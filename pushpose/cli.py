"""The ``pushpose`` command line.

Exit status: 0 on success; 2 for a bad scenario, command line or environment (unknown or
unavailable backend, unwritable output), with a one-line message; 1 when a backend fails
on a valid scenario.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from pushpose.errors import BackendError, BackendUnavailable, ScenarioError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the contract's exit-2 message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ScenarioError(message, key=self.prog)


def _check_writable_file(path: Path) -> None:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ScenarioError("output folder does not exist", file=str(path), key="--out")
    if not os.access(parent, os.W_OK):
        raise ScenarioError("output folder is not writable", file=str(path), key="--out")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pushpose.registry import make_backend
    from pushpose.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = Path(args.out)
    _check_writable_file(out)
    backend = make_backend(args.backend)
    traj = backend.run(scenario)
    traj.to_csv(out)
    if not args.quiet:
        lost = [e for e in traj.events if e.kind in ("contact_lost", "recontact", "off_finger_end")]
        note = f", {lost[0].kind} at t = {lost[0].t:.4g} s" if lost else ""
        print(
            f"{scenario.name}: {len(traj)} rows on '{args.backend}' in "
            f"{traj.meta['wall_time_s'] * 1e3:.1f} ms{note} -> {out}",
            file=sys.stderr,
        )
    return 0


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

    for register in _EXTRA_COMMANDS:
        register(sub)
    return parser


#: Subcommand registrars added by other modules: each takes the subparsers object.
_EXTRA_COMMANDS: list[Callable[[argparse._SubParsersAction], None]] = []


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pushpose`` console command; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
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
    except KeyboardInterrupt:
        print("pushpose: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
