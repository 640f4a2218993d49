"""``pybullet``, imported without the "pybullet build time: ..." line it prints.

pybullet's C extension writes that line from C, not through ``sys.stdout`` (on a terminal
to file descriptor 1, into a pipe to 2) when it is first imported, which pollutes
``pushpose backends`` and any machine-readable output. The import here points descriptors
1 and 2 at ``os.devnull`` for its duration and restores them afterwards; every module of
this package takes ``pb`` from here. Anything else the C import prints is dropped too; an
import failure is still raised as an exception.
"""

from __future__ import annotations

import contextlib
import os
import sys

__all__ = ["pb"]


def _quiet_import():
    """Import pybullet with file descriptors 1 and 2 pointed at ``os.devnull``; return it."""
    if "pybullet" in sys.modules and sys.modules["pybullet"] is not None:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, ValueError, OSError):  # no usable stream
            stream.flush()
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no descriptors to silence
        import pybullet

        return pybullet
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
        finally:
            os.close(devnull)
        import pybullet
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
    return pybullet


pb = _quiet_import()
