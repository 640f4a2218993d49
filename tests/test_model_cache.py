"""ModelCache.cached: the key is read off the build function's signature (every argument in
its order, defaults filled in, a mapping as its sorted items), the same content shares one
model, any difference builds another, and the engines' cached_model keep build_model's
signature."""

import hashlib
import importlib
import inspect
import pickle

import pytest

from pushpose.engines.model_cache import ModelCache


def _build(shape, settings, *, mass, g=9.81, pressure=None):
    """A stand-in build: a fresh list recording its arguments."""
    return [shape, dict(settings), mass, g, pressure]


def _cache():
    calls = []

    def build(*args, **kwargs):
        calls.append((args, kwargs))
        return _build(*args, **kwargs)

    build.__signature__ = inspect.signature(_build)
    cache = ModelCache(4)
    return cache, cache.cached(build, list, "cached_thing", "doc"), calls


def _key(parts):
    return hashlib.sha256(pickle.dumps(parts, protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()


def test_the_key_is_every_argument_in_signature_order_with_defaults_and_sorted_settings():
    cache, cached, _ = _cache()
    cached("tri", {"b": 2, "a": 1}, mass=0.1)
    # the tuple the engines spelled out by hand before (shape, sorted settings, the numbers...)
    assert list(cache) == [_key(("tri", [("a", 1), ("b", 2)], 0.1, 9.81, None))]


def test_equal_content_shares_a_model_and_any_difference_builds_another():
    cache, cached, calls = _cache()
    first = cached("tri", {"a": 1, "b": 2}, mass=0.1)
    again = cached("tri", {"b": 2, "a": 1}, mass=0.1, g=9.81)  # same content, other order
    assert len(calls) == 1 and len(cache) == 1
    assert again == first and again is not first  # handed out through the handout (a copy)
    assert again is not next(iter(cache.values()))
    cached("tri", {"a": 1, "b": 2}, mass=0.1, g=9.8)
    cached("tri", {"a": 1, "b": 3}, mass=0.1)
    cached("tri", {"a": 1, "b": 2}, mass=0.1, pressure="tripod")
    assert len(calls) == 4 and len(cache) == 4
    # the build gets the caller's own arguments
    assert calls[0] == (("tri", {"a": 1, "b": 2}), {"mass": 0.1})


def test_a_wrong_call_is_a_type_error_and_builds_nothing():
    cache, cached, calls = _cache()
    with pytest.raises(TypeError):
        cached("tri", {}, mas=0.1)
    with pytest.raises(TypeError):
        cached("tri", {})
    assert calls == [] and len(cache) == 0


def test_the_wrapper_has_the_build_signature_its_name_and_doc():
    _, cached, _ = _cache()
    assert inspect.signature(cached) == inspect.signature(_build)
    assert cached.__name__ == "cached_thing" and cached.__doc__ == "doc"


@pytest.mark.parametrize("engine", ["mujoco", "drake"])
def test_the_engines_cached_model_has_build_models_signature(engine):
    if engine == "drake":
        pytest.importorskip("pydrake")  # optional (the [drake] extra); MuJoCo is a dependency
    mod = importlib.import_module(f"pushpose.engines.{engine}.model")
    assert inspect.signature(mod.cached_model) == inspect.signature(mod.build_model)
    assert mod.cached_model.__name__ == "cached_model" and "build_model" in mod.cached_model.__doc__
