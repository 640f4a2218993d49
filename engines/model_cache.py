"""Built engine models kept per process, keyed by the content of what they were built from.

An engine backend builds one model per scenario and recipe (bodies, contact pairs, the
engine's compiler) and the samples of a sweep share it. :class:`ModelCache` keeps the few
most recently used, keyed by the SHA-256 of the pickled build arguments (shape, finger,
pressure, every setting, the numbers), so equal content shares a model and any difference
builds a new one. It is a dict from key to model, most recent last.
"""

from __future__ import annotations

import hashlib
import pickle
from collections import OrderedDict
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["ModelCache"]

M = TypeVar("M")


class ModelCache(OrderedDict[str, M]):
    """At most ``size`` models, the least recently used dropped first."""

    def __init__(self, size: int):
        super().__init__()
        self.size = size

    def get_or_build(self, parts: tuple[Any, ...], build: Callable[[], M]) -> M:
        """The model built from ``parts`` (picklable; their content is the key), from the
        cache or, the first time, ``build()``."""
        key = hashlib.sha256(pickle.dumps(parts, protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()
        model = self.get(key)
        if model is None:
            model = build()
            self[key] = model
            while len(self) > self.size:
                self.popitem(last=False)
        else:
            self.move_to_end(key)
        return model
