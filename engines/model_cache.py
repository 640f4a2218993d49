"""Built engine models kept per process, keyed by the content of what they were built from.

An engine backend builds one model per scenario and recipe (bodies, contact pairs, the
engine's compiler) and the samples of a sweep share it. :class:`ModelCache` keeps the few
most recently used, keyed by the SHA-256 of the pickled build arguments (shape, finger,
pressure, every setting, the numbers), so equal content shares a model and any difference
builds a new one. It is a dict from key to model, most recent last.

:meth:`ModelCache.cached` wraps an engine's ``build_model`` so that its key is read off the
one definition of what builds a model, ``build_model``'s signature: every argument, in the
signature's order, defaults filled in, a mapping (the settings) as its sorted items.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import pickle
from collections import OrderedDict
from collections.abc import Callable, Mapping
from typing import Any, ParamSpec, TypeVar

__all__ = ["ModelCache"]

M = TypeVar("M")
P = ParamSpec("P")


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

    def cached(self, build: Callable[P, M], handout: Callable[[M], M], name: str, doc: str) -> Callable[P, M]:
        """``build`` through this cache, as a function ``name`` with ``build``'s signature and
        the docstring ``doc``: a call binds its arguments to that signature (a wrong call is a
        TypeError, as for ``build``), fills in the defaults, and keys the model by every
        argument in the signature's order, a mapping as its sorted items (so the settings'
        order does not matter); the model, cached or built by ``build`` with the call's own
        arguments, is handed out as ``handout(model)`` (a copy the caller may change)."""
        signature = inspect.signature(build)

        @functools.wraps(build)
        def cached_build(*args: P.args, **kwargs: P.kwargs) -> M:
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            parts = tuple(
                sorted(v.items()) if isinstance(v, Mapping) else v for v in bound.arguments.values()
            )
            return handout(self.get_or_build(parts, lambda: build(*args, **kwargs)))

        cached_build.__name__ = cached_build.__qualname__ = name
        cached_build.__doc__ = doc
        return cached_build
