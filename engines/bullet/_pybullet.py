"""``pybullet``, imported without the "pybullet build time: ..." line it prints.

pybullet's C extension writes that line to the process's standard output (file
descriptor 1, from C, not through ``sys.stdout``) when it is first imported, which pollutes
``pushpose backends`` and any machine-readable output. The import here points descriptor 1
at ``os.devnull`` for its duration and restores it afterwards; every module of this package
takes ``pb`` from here. Anything else the import writes to descriptor 1 is dropped too;
its errors (stderr, exceptions) are untouched.
"""

from __future__ import annotations

import contextlib
import os
import sys

__all__ = ["pb"]


def _quiet_import():
    """Import pybullet with file descriptor 1 pointed at ``os.devnull``; return the module."""
    if "pybullet" in sys.modules and sys.modules["pybullet"] is not None:
        return sys.modules["pybullet"]
    with contextlib.suppress(AttributeError, ValueError, OSError):  # no usable Python stdout
        sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no descriptor 1 to silence
        import pybullet

        return pybullet
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
        finally:
            os.close(devnull)
        import pybullet
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return pybullet


pb = _quiet_import()
