"""The commit stamp that committed results files carry (pushpose.provenance)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from pushpose.provenance import checkout_commit

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")


def _git(repo: Path, *args: str) -> str:
    env_args = ["-c", "user.name=t", "-c", "user.email=t@example.org"]
    return subprocess.run(
        ["git", *env_args, *args], cwd=repo, check=True, capture_output=True, text=True
    ).stdout.strip()


def test_commit_then_dirty_then_outside_a_checkout(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    repo.mkdir()
    _git(repo, "init", "-q")
    (repo / "a.txt").write_text("one\n")
    _git(repo, "add", "a.txt")
    _git(repo, "commit", "-q", "-m", "one")
    head = _git(repo, "rev-parse", "HEAD")
    assert checkout_commit(repo) == head
    (repo / "untracked.txt").write_text("not tracked\n")
    assert checkout_commit(repo) == head  # untracked files do not make it dirty
    (repo / "a.txt").write_text("two\n")
    assert checkout_commit(repo) == head + "-dirty"
    outside = tmp_path / "plain"
    outside.mkdir()
    assert checkout_commit(outside) == "unknown"
