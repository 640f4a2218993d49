"""Scenario files: parsing, validation and the immutable :class:`Scenario` value.

The file format is the contract in ``docs/scenario-format.md`` (SI units, angles in
degrees). Every problem is reported as a :class:`~pushpose.errors.ScenarioError` whose
one-line message names the file, the dotted key and the reason; nothing is run on a
scenario that failed validation.

Structural checks (types, ranges, unknown keys) live here; checks that need geometry
(convexity, s0 on a vertex, whether the finger can touch the object) are in
:func:`pushpose.geometry.validate_geometry`, which :func:`load_scenario` calls too.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pushpose.errors import ScenarioError

__all__ = [
    "MAX_DURATION_S",
    "MAX_OUTPUT_ROWS",
    "MAX_SWEEP_SAMPLES",
    "ContactSpec",
    "FingerSpec",
    "MotionSegment",
    "ObjectSpec",
    "PlaneSpec",
    "PressureSpec",
    "Scenario",
    "StartSpec",
    "Sweep",
    "SweepValues",
    "load_scenario",
    "parse_scenario",
]

_NAME_RE = re.compile(r"^[A-Za-z0-9_-]+$")
#: the contract's three bounds, then the extension ``contact_mismatch`` (a fraction of rows)
TOLERANCE_KEYS = ("u_max_deg", "theta_end_deg", "position_end_m", "contact_mismatch")

#: The most samples one ``[sweep]`` may have; a larger one is refused (exit 2). Every sample
#: is one push per backend, each a few ms (analytic) to a second (MuJoCo), plus a few files:
#: 10 000 samples is already hours of engine time on two cores.
MAX_SWEEP_SAMPLES = 10_000

#: The longest push, s, and the most output rows (duration / output.dt) one push may have;
#: longer is refused (exit 2). The bundled pushes last 1 to 2 s; engines step at 0.1 to 1 ms,
#: so a 600 s push is already millions of engine steps.
MAX_DURATION_S = 600.0

#: The fields a ``[sweep]`` may vary, with the range every value must have (as in the file)
#: and the shape that uses the field (None: every shape).
SWEEPABLE: dict[str, tuple[str, str | None]] = {
    "start.s0": ("any", None),
    "start.u0": ("any", None),
    "plane.mu": (">= 0", None),
    "plane.g": ("> 0", None),
    "contact.mu": (">= 0", None),
    "object.mass": ("> 0", None),
    "finger.radius": ("> 0", "disc"),
    "finger.length": ("> 0", "line"),
    "finger.angle": ("any", None),
    "output.dt": ("> 0", None),
}
MAX_OUTPUT_ROWS = 1_000_000


@dataclass(frozen=True)
class ObjectSpec:
    """The pushed object. ``vertices``: polygon vertices (n, 2) in m, as listed in the file."""

    shape: str
    vertices: tuple[tuple[float, float], ...] | None = None
    semi_axes: tuple[float, float] | None = None
    mass: float = 0.1


@dataclass(frozen=True)
class FingerSpec:
    """The pushing finger; ``angle`` (deg) rotates the finger frame, fixed in time."""

    shape: str
    radius: float | None = None
    semi_axes: tuple[float, float] | None = None
    length: float | None = None
    angle: float = 0.0


@dataclass(frozen=True)
class PressureSpec:
    """Support pressure ``[plane.pressure]`` as written (checked on the shape by
    :func:`pushpose.pressure.resolve_pressure`): ``kind`` ``"uniform"``, ``"linear"``
    (density and pressure proportional to 1 + gradient.p, body frame, 1/m) or ``"points"``
    (support ``points`` (k, 2) m, body frame, optional ``weights`` (k,) > 0 and the points'
    ``torsion_radius``, m, default 1e-3 of the object's radius)."""

    kind: str = "uniform"
    gradient: tuple[float, float] | None = None
    points: tuple[tuple[float, float], ...] | None = None
    weights: tuple[float, ...] | None = None
    torsion_radius: float | None = None


@dataclass(frozen=True)
class PlaneSpec:
    """Support plane: Coulomb coefficient ``mu``, gravity ``g`` (m/s^2) and the support
    ``pressure`` distribution (uniform by default)."""

    mu: float
    g: float = 9.81
    pressure: PressureSpec = PressureSpec()


@dataclass(frozen=True)
class ContactSpec:
    """Finger-object contact; ``mu`` is its Coulomb coefficient (0: the paper's model)."""

    mu: float = 0.0


@dataclass(frozen=True)
class StartSpec:
    """Initial contact: ``s0`` (m) on the object boundary, ``u0`` on the finger (deg, or m)."""

    s0: float
    u0: float


@dataclass(frozen=True)
class MotionSegment:
    """One piece of the finger motion: constant ``acceleration`` (m/s^2) for ``duration`` s."""

    duration: float
    acceleration: tuple[float, float]


class SweepValues(Sequence[float]):
    """The values of a sweep, immutable: an explicit list, or ``num`` evenly spaced values from
    ``start`` to ``stop`` (included) computed on demand, never stored.

    A sample's scenario keeps its sweep, so this object is shared, never copied (``copy`` and
    ``deepcopy`` return it) and its ``repr`` is short: hashing a sample stays O(1) in the
    sweep's size.
    """

    __slots__ = ("_explicit", "_num", "_start", "_step")

    def __init__(
        self,
        explicit: Sequence[float] | None = None,
        *,
        start: float = 0.0,
        stop: float = 0.0,
        num: int = 0,
    ):
        self._explicit = tuple(float(v) for v in explicit) if explicit is not None else None
        self._start = float(start)
        self._num = len(self._explicit) if self._explicit is not None else int(num)
        self._step = (float(stop) - self._start) / (self._num - 1) if self._num > 1 else 0.0

    def __len__(self) -> int:
        return self._num

    def __getitem__(self, i):  # type: ignore[override]
        if isinstance(i, slice):
            return tuple(self[j] for j in range(*i.indices(self._num)))
        if i < 0:
            i += self._num
        if not 0 <= i < self._num:
            raise IndexError("sweep value index out of range")
        if self._explicit is not None:
            return self._explicit[i]
        return float(self._start + i * self._step)

    def __iter__(self) -> Iterator[float]:
        return (self[i] for i in range(self._num))

    def __eq__(self, other: object) -> bool:
        if isinstance(other, SweepValues):
            return self._key() == other._key()
        if isinstance(other, tuple | list):
            return tuple(self) == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._key())

    def _key(self) -> tuple:
        if self._explicit is not None:
            return ("values", self._explicit)
        return ("linspace", self._start, self._step, self._num)

    def __repr__(self) -> str:
        if self._explicit is not None and self._num <= 8:
            return f"SweepValues({list(self._explicit)!r})"
        if self._explicit is not None:
            import hashlib

            digest = hashlib.sha256(repr(self._explicit).encode()).hexdigest()[:16]
            return f"SweepValues(<{self._num} values, sha256 {digest}>)"
        return f"SweepValues(start={self._start!r}, step={self._step!r}, num={self._num})"

    def __copy__(self) -> SweepValues:
        return self

    def __deepcopy__(self, memo: dict) -> SweepValues:
        return self


@dataclass(frozen=True)
class Sweep:
    """One scenario field (``parameter``, a dotted key) varied over ``values`` (a lazy
    :class:`SweepValues`, or any sequence of numbers)."""

    parameter: str
    values: Sequence[float]


@dataclass(frozen=True)
class Scenario:
    """A validated push scenario. Immutable; derive variants with :meth:`replace_value`."""

    name: str
    object: ObjectSpec
    finger: FingerSpec
    plane: PlaneSpec
    start: StartSpec
    motion: tuple[MotionSegment, ...]
    contact: ContactSpec = ContactSpec()
    description: str = ""
    output_dt: float = 0.01
    sweep: Sweep | None = None
    tolerance: Mapping[str, Any] = field(default_factory=dict)
    backends: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    source: str | None = None

    @property
    def duration(self) -> float:
        """Total push duration, s."""
        return float(sum(seg.duration for seg in self.motion))

    def replace_value(self, dotted_key: str, value: Any) -> Scenario:
        """Return a copy with one scalar field (for example ``"start.s0"``) replaced."""
        if dotted_key == "output.dt":
            return dataclasses.replace(self, output_dt=value)
        table, _, key = dotted_key.partition(".")
        if table not in ("object", "finger", "plane", "start", "contact") or not key or "." in key:
            raise ScenarioError(f"cannot vary '{dotted_key}'", file=self.source, key="sweep.parameter")
        sub = getattr(self, table)
        if key not in {f.name for f in dataclasses.fields(sub)}:
            raise ScenarioError(f"unknown field '{dotted_key}'", file=self.source, key="sweep.parameter")
        return dataclasses.replace(self, **{table: dataclasses.replace(sub, **{key: value})})

    @property
    def n_samples(self) -> int:
        """How many samples :meth:`samples` yields (1 without a sweep)."""
        return 1 if self.sweep is None else len(self.sweep.values)

    def samples(self) -> Iterator[tuple[float | None, Scenario]]:
        """The sweep's samples as ``(value, scenario)``, generated one at a time; one
        ``(None, self)`` without a sweep."""
        if self.sweep is None:
            yield (None, self)
            return
        for v in self.sweep.values:
            yield (v, self.replace_value(self.sweep.parameter, v))


# ---------------------------------------------------------------------------------------
# Parsing
# ---------------------------------------------------------------------------------------


class _Reader:
    """Reads typed values out of a TOML table, naming the dotted key in every error."""

    def __init__(self, file: str | None):
        self.file = file

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(reason, file=self.file, key=key)

    def table(self, data: Mapping[str, Any], key: str, *, required: bool = True) -> dict[str, Any]:
        value = data.get(key.rsplit(".", 1)[-1])
        if value is None:
            if required:
                raise self.fail(key, "missing required table")
            return {}
        if not isinstance(value, dict):
            raise self.fail(key, "must be a table")
        return value

    def check_keys(self, data: Mapping[str, Any], prefix: str, allowed: set[str]) -> None:
        for k in data:
            if k not in allowed:
                where = f"{prefix}.{k}" if prefix else k
                raise self.fail(where, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def number(
        self,
        data: Mapping[str, Any],
        prefix: str,
        key: str,
        *,
        default: float | None = None,
        required: bool = False,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> float | None:
        where = f"{prefix}.{key}" if prefix else key
        if key not in data:
            if required:
                raise self.fail(where, "missing required value")
            return default
        return self.as_number(data[key], where, positive=positive, nonnegative=nonnegative)

    def as_number(
        self, value: Any, where: str, *, positive: bool = False, nonnegative: bool = False
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"must be a number, got {type(value).__name__}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(where, f"must be finite, got {value}")
        if positive and x <= 0:
            raise self.fail(where, f"must be > 0, got {value}")
        if nonnegative and x < 0:
            raise self.fail(where, f"must be >= 0, got {value}")
        return x

    def pair(self, value: Any, where: str, *, positive: bool = False) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            raise self.fail(where, "must be a list of two numbers")
        a, b = (self.as_number(v, f"{where}[{i}]", positive=positive) for i, v in enumerate(value))
        return (a, b)

    def string(
        self, data: Mapping[str, Any], prefix: str, key: str, choices: tuple[str, ...] | None = None
    ) -> str:
        where = f"{prefix}.{key}" if prefix else key
        if key not in data:
            raise self.fail(where, "missing required value")
        value = data[key]
        if not isinstance(value, str):
            raise self.fail(where, f"must be a string, got {type(value).__name__}")
        if choices is not None and value not in choices:
            raise self.fail(where, f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}")
        return value


def _parse_object(r: _Reader, data: dict[str, Any]) -> ObjectSpec:
    shape = r.string(data, "object", "shape", ("polygon", "ellipse"))
    if shape == "polygon":
        r.check_keys(data, "object", {"shape", "vertices", "mass"})
        if "vertices" not in data:
            raise r.fail("object.vertices", "missing required value for a polygon")
        raw = data["vertices"]
        if not isinstance(raw, list):
            raise r.fail("object.vertices", "must be a list of [x, y] pairs")
        verts = tuple(r.pair(v, f"object.vertices[{i}]") for i, v in enumerate(raw))
        if len(verts) < 3:
            raise r.fail("object.vertices", f"a polygon needs at least 3 vertices, got {len(verts)}")
        mass = r.number(data, "object", "mass", default=0.1, positive=True)
        return ObjectSpec(shape=shape, vertices=verts, mass=float(mass))
    r.check_keys(data, "object", {"shape", "semi_axes", "mass"})
    if "semi_axes" not in data:
        raise r.fail("object.semi_axes", "missing required value for an ellipse")
    axes = r.pair(data["semi_axes"], "object.semi_axes", positive=True)
    mass = r.number(data, "object", "mass", default=0.1, positive=True)
    return ObjectSpec(shape=shape, semi_axes=axes, mass=float(mass))


def _parse_finger(r: _Reader, data: dict[str, Any]) -> FingerSpec:
    shape = r.string(data, "finger", "shape", ("disc", "ellipse", "line"))
    size_key = {"disc": "radius", "ellipse": "semi_axes", "line": "length"}[shape]
    r.check_keys(data, "finger", {"shape", "angle", size_key})
    angle = float(r.number(data, "finger", "angle", default=0.0))
    if size_key not in data:
        raise r.fail(f"finger.{size_key}", f"missing required value for a {shape} finger")
    if shape == "disc":
        radius = r.number(data, "finger", "radius", required=True, positive=True)
        return FingerSpec(shape=shape, radius=radius, angle=angle)
    if shape == "ellipse":
        axes = r.pair(data["semi_axes"], "finger.semi_axes", positive=True)
        return FingerSpec(shape=shape, semi_axes=axes, angle=angle)
    length = r.number(data, "finger", "length", required=True, positive=True)
    return FingerSpec(shape=shape, length=length, angle=angle)


def _parse_pressure(r: _Reader, data: dict[str, Any]) -> PressureSpec:
    where = "plane.pressure"
    if "kind" not in data:
        if data:  # an unknown key is named first: it may be a misspelt kind
            r.check_keys(data, where, {"kind", "gradient", "points", "weights", "torsion_radius"})
            raise r.fail(f"{where}.kind", "missing required value ('uniform', 'linear' or 'points')")
        return PressureSpec()
    kind = r.string(data, where, "kind", ("uniform", "linear", "points"))
    if kind == "uniform":
        r.check_keys(data, where, {"kind"})
        return PressureSpec()
    if kind == "linear":
        r.check_keys(data, where, {"kind", "gradient"})
        if "gradient" not in data:
            raise r.fail(f"{where}.gradient", "missing required value [gx, gy] (1/m) for a linear pressure")
        return PressureSpec(kind=kind, gradient=r.pair(data["gradient"], f"{where}.gradient"))
    r.check_keys(data, where, {"kind", "points", "weights", "torsion_radius"})
    if "points" not in data:
        raise r.fail(f"{where}.points", "missing required value [[x, y], ...] (m, body frame)")
    raw = data["points"]
    if not isinstance(raw, list):
        raise r.fail(f"{where}.points", "must be a list of [x, y] pairs")
    pts = tuple(r.pair(v, f"{where}.points[{i}]") for i, v in enumerate(raw))
    if len(pts) < 3:
        raise r.fail(f"{where}.points", f"needs at least 3 support points, got {len(pts)}")
    weights = None
    if "weights" in data:
        raw_w = data["weights"]
        if not isinstance(raw_w, list):
            raise r.fail(f"{where}.weights", "must be a list of numbers")
        weights = tuple(r.as_number(v, f"{where}.weights[{i}]", positive=True) for i, v in enumerate(raw_w))
        if len(weights) != len(pts):
            raise r.fail(
                f"{where}.weights",
                f"needs one weight per support point: {len(weights)} weights for {len(pts)} points",
            )
    torsion = r.number(data, where, "torsion_radius", nonnegative=True)
    return PressureSpec(kind=kind, points=pts, weights=weights, torsion_radius=torsion)


def _parse_motion(r: _Reader, data: dict[str, Any]) -> tuple[MotionSegment, ...]:
    r.check_keys(data, "motion", {"acceleration", "duration", "segments"})
    if "segments" in data:
        if "acceleration" in data or "duration" in data:
            raise r.fail("motion.segments", "give either segments or acceleration and duration")
        raw = data["segments"]
        if not isinstance(raw, list) or not raw:
            raise r.fail("motion.segments", "must be a non-empty list of tables")
        segs = []
        for i, seg in enumerate(raw):
            where = f"motion.segments[{i}]"
            if not isinstance(seg, dict):
                raise r.fail(where, "must be a table {duration = ..., acceleration = [ax, ay]}")
            r.check_keys(seg, where, {"duration", "acceleration"})
            dur = r.number(seg, where, "duration", required=True, positive=True)
            if "acceleration" not in seg:
                raise r.fail(f"{where}.acceleration", "missing required value")
            acc = r.pair(seg["acceleration"], f"{where}.acceleration")
            segs.append(MotionSegment(duration=float(dur), acceleration=acc))
        return tuple(segs)
    if "acceleration" not in data:
        raise r.fail("motion.acceleration", "missing required value")
    acc = r.pair(data["acceleration"], "motion.acceleration")
    dur = r.number(data, "motion", "duration", required=True, positive=True)
    return (MotionSegment(duration=float(dur), acceleration=acc),)


def _parse_sweep(r: _Reader, data: dict[str, Any], finger_shape: str) -> Sweep:
    r.check_keys(data, "sweep", {"parameter", "values", "start", "stop", "num"})
    param = r.string(data, "sweep", "parameter")
    if param not in SWEEPABLE:
        raise r.fail("sweep.parameter", f"cannot vary {param!r} (can: {', '.join(SWEEPABLE)})")
    needs = SWEEPABLE[param][1]
    if needs is not None and needs != finger_shape:
        raise r.fail("sweep.parameter", f"{param} is not a field of a {finger_shape} finger")
    if "values" in data:
        if any(k in data for k in ("start", "stop", "num")):
            raise r.fail("sweep.values", "give either values or start, stop and num")
        raw = data["values"]
        if not isinstance(raw, list) or not raw:
            raise r.fail("sweep.values", "must be a non-empty list of numbers")
        if len(raw) > MAX_SWEEP_SAMPLES:
            raise r.fail("sweep.values", f"{len(raw)} values: at most {MAX_SWEEP_SAMPLES} samples per sweep")
        values = SweepValues([r.as_number(v, f"sweep.values[{i}]") for i, v in enumerate(raw)])
    else:
        start = r.number(data, "sweep", "start", required=True)
        stop = r.number(data, "sweep", "stop", required=True)
        num = data.get("num")
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise r.fail("sweep.num", "must be a whole number >= 1")
        if num > MAX_SWEEP_SAMPLES:
            raise r.fail("sweep.num", f"{num} samples: at most {MAX_SWEEP_SAMPLES} per sweep")
        values = SweepValues(start=float(start), stop=float(stop), num=num)
    return Sweep(parameter=param, values=values)


def _parse_tolerance(r: _Reader, data: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if key in TOLERANCE_KEYS:
            out[key] = r.as_number(value, f"tolerance.{key}", nonnegative=True)
        elif key == "include_sensitive":
            if not isinstance(value, bool):
                raise r.fail("tolerance.include_sensitive", "must be true or false")
            out[key] = value
        elif isinstance(value, dict):
            sub = {}
            for k2, v2 in value.items():
                if k2 not in TOLERANCE_KEYS:
                    raise r.fail(
                        f"tolerance.{key}.{k2}",
                        f"unknown key (allowed: {', '.join(TOLERANCE_KEYS)})",
                    )
                sub[k2] = r.as_number(v2, f"tolerance.{key}.{k2}", nonnegative=True)
            out[key] = sub
        else:
            raise r.fail(
                f"tolerance.{key}",
                f"unknown key (allowed: {', '.join(TOLERANCE_KEYS)}, include_sensitive, "
                "or a [tolerance.BACKEND] table)",
            )
    return out


def _check_backend_tables(
    r: _Reader, backends: Mapping[str, Mapping[str, Any]], tolerance: Mapping[str, Any]
) -> None:
    """Refuse a ``[backends.NAME]`` or ``[tolerance.NAME]`` table naming no known backend, and
    any setting a known backend does not declare (checked against the registry's settings
    declarations, whichever backend will run). A backend that is known but cannot be
    imported here cannot run either; its settings are left unchecked."""
    from pushpose.errors import BackendUnavailable
    from pushpose.registry import backend_names, get_backend

    tables = [(f"backends.{b}", b) for b in backends]
    tables += [(f"tolerance.{b}", b) for b, v in tolerance.items() if isinstance(v, dict)]
    if not tables:
        return
    known = backend_names()
    for where, name in tables:
        if name not in known:
            raise r.fail(where, f"unknown backend '{name}' (known: {', '.join(known)})")
    for name, settings in backends.items():
        try:
            cls = get_backend(name)
        except BackendUnavailable:
            continue
        cls.resolve_settings(settings, where=f"backends.{name}", file=r.file)


def parse_scenario(data: Mapping[str, Any], *, source: str | None = None) -> Scenario:
    """Validate a parsed TOML mapping and build a :class:`Scenario`.

    Raises :class:`ScenarioError` naming ``source`` and the offending dotted key.
    """
    from pushpose.geometry import validate_geometry
    from pushpose.pressure import validate_pressure

    r = _Reader(source)
    top = {
        "name",
        "description",
        "object",
        "finger",
        "plane",
        "contact",
        "start",
        "motion",
        "output",
        "sweep",
        "tolerance",
        "backends",
    }
    r.check_keys(data, "", top)
    name = r.string(data, "", "name")
    if not _NAME_RE.match(name):
        raise r.fail("name", f"must use only letters, digits, '-' and '_', got {name!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise r.fail("description", "must be a string")

    obj = _parse_object(r, r.table(data, "object"))
    finger = _parse_finger(r, r.table(data, "finger"))

    plane_t = r.table(data, "plane")
    r.check_keys(plane_t, "plane", {"mu", "g", "pressure"})
    plane = PlaneSpec(
        mu=float(r.number(plane_t, "plane", "mu", required=True, nonnegative=True)),
        g=float(r.number(plane_t, "plane", "g", default=9.81, positive=True)),
        pressure=_parse_pressure(r, r.table(plane_t, "plane.pressure", required=False)),
    )
    contact_t = r.table(data, "contact", required=False)
    r.check_keys(contact_t, "contact", {"mu"})
    contact = ContactSpec(mu=float(r.number(contact_t, "contact", "mu", default=0.0, nonnegative=True)))

    start_t = r.table(data, "start")
    r.check_keys(start_t, "start", {"s0", "u0"})
    start = StartSpec(
        s0=float(r.number(start_t, "start", "s0", required=True)),
        u0=float(r.number(start_t, "start", "u0", required=True)),
    )
    motion = _parse_motion(r, r.table(data, "motion"))

    output_t = r.table(data, "output", required=False)
    r.check_keys(output_t, "output", {"dt"})
    output_dt = float(r.number(output_t, "output", "dt", default=0.01, positive=True))

    sweep = None
    if "sweep" in data:
        sweep = _parse_sweep(r, r.table(data, "sweep"), finger.shape)
    tolerance = _parse_tolerance(r, r.table(data, "tolerance", required=False))
    backends_t = r.table(data, "backends", required=False)
    backends: dict[str, dict[str, Any]] = {}
    for bname, settings in backends_t.items():
        if not isinstance(settings, dict):
            raise r.fail(f"backends.{bname}", "must be a table of settings")
        backends[bname] = dict(settings)
    _check_backend_tables(r, backends, tolerance)

    scenario = Scenario(
        name=name,
        description=description,
        object=obj,
        finger=finger,
        plane=plane,
        contact=contact,
        start=start,
        motion=motion,
        output_dt=output_dt,
        sweep=sweep,
        tolerance=tolerance,
        backends=backends,
        source=source,
    )
    if sweep is not None:
        from pushpose.progress import progress

        where = f"checking {Path(source).name if source else name}"
        samples = progress(scenario.samples(), total=scenario.n_samples, desc=where, unit="sample")
        for i, (_, sample) in enumerate(samples):
            r.as_number(
                sample_value(sample),
                f"sweep.values[{i}]",
                positive=SWEEPABLE[sweep.parameter][0] == "> 0",
                nonnegative=SWEEPABLE[sweep.parameter][0] == ">= 0",
            )
            _check_size(r, sample, f"sweep.values[{i}]")
            validate_geometry(sample, key_hint=f"sweep.values[{i}]")
            validate_pressure(sample)
    else:
        _check_size(r, scenario, None)
        validate_geometry(scenario)
        validate_pressure(scenario)
    return scenario


def sample_value(sample: Scenario) -> float:
    """The value of a sample's swept field."""
    assert sample.sweep is not None
    if sample.sweep.parameter == "output.dt":
        return sample.output_dt
    table, _, key = sample.sweep.parameter.partition(".")
    return getattr(getattr(sample, table), key)


def _check_size(r: _Reader, sc: Scenario, hint: str | None) -> None:
    """Refuse a push longer than MAX_DURATION_S or with more than MAX_OUTPUT_ROWS rows."""
    swept = sc.sweep.parameter if sc.sweep is not None and hint else ""
    if sc.duration > MAX_DURATION_S:
        key = "motion.segments" if len(sc.motion) > 1 else "motion.duration"
        raise r.fail(key, f"a push of {sc.duration:g} s: at most {MAX_DURATION_S:g} s")
    rows = sc.duration / sc.output_dt
    if rows > MAX_OUTPUT_ROWS:
        key = hint if swept == "output.dt" else "output.dt"
        raise r.fail(key, f"{rows:.3g} output rows (duration / output.dt): at most {MAX_OUTPUT_ROWS}")


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("no such scenario file", file=source) from None
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror}", file=source) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"not UTF-8 text (byte {exc.start}): a scenario is a TOML file", file=source
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"malformed TOML: {exc}", file=source) from None
    return parse_scenario(data, source=source)
