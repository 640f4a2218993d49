"""Where a committed results file came from: the git commit of the checkout that made it.

Results files (``reports/*/``) record this beside the command that made them, so a figure
in the docs can be traced to the code that measured it. The code's identity for caching
is :func:`pushpose.fingerprint.source_hash`, not this: a commit says nothing about
uncommitted edits beyond the ``-dirty`` flag.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

__all__ = ["checkout_commit"]


def _git(args: list[str], where: Path) -> str:
    return subprocess.run(
        ["git", *args], cwd=where, capture_output=True, text=True, check=True
    ).stdout.strip()


def checkout_commit(where: Path | str | None = None) -> str:
    """The commit checked out at ``where`` (default: this package's folder), with
    ``-dirty`` appended when tracked files differ from it; ``unknown`` outside a git
    checkout (an installed wheel) or without git."""
    here = Path(where) if where is not None else Path(__file__).resolve().parent
    try:
        head = _git(["rev-parse", "HEAD"], here)
        dirty = _git(["status", "--porcelain", "--untracked-files=no"], here)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")
