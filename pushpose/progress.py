"""Progress for loops that may run long: a bar on stderr that appears only once the loop has
taken longer than :data:`DELAY_S`, so short loops print nothing and long ones show within it.

The command line turns bars off for ``--quiet`` with :func:`set_enabled`; library callers see
bars only on long loops.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

__all__ = ["DELAY_S", "enabled", "progress", "set_enabled"]

T = TypeVar("T")

#: A bar appears once its loop has run this long, s (well within the 2 s a user waits for a sign).
DELAY_S = 0.5

_ENABLED = True


def set_enabled(on: bool) -> None:
    """Turn every delayed bar on or off (the CLI's ``--quiet`` turns them off)."""
    global _ENABLED
    _ENABLED = bool(on)


def enabled() -> bool:
    """Whether delayed bars are on."""
    return _ENABLED


def progress(
    items: Iterable[T], *, total: int, desc: str, unit: str = "it", min_total: int = 50
) -> Iterator[T]:
    """``items``, with a tqdm bar on stderr shown after :data:`DELAY_S` when there are at least
    ``min_total`` of them (fewer: no bar, and tqdm is not even imported)."""
    if not _ENABLED or total < min_total:
        yield from items
        return
    from tqdm import tqdm

    with tqdm(items, total=total, desc=desc, unit=unit, delay=DELAY_S, file=sys.stderr, leave=False) as bar:
        yield from bar
