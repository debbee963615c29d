"""The JSON exchange format of docs/DESIGN.md (version 2; version 1 files are read too): read,
validate and write entity files.

A file is {"format": "offset-inspector", "version": 2, "entities": [...]}; each entity has a
`kind` and becomes an engine object:

- "bspline_surface" <-> bspline.BSplineSurface; version 2 adds its optional `trims`, the
  trimming loops in (u, v) (formats.trims: a list of loops, the outer first, each a list of
  2-D curves {"degree", "knots", "points" n x 2, optional "weights"}), held on the surface as
  its attribute `trims` (a list of lists of 2-D BSplineCurves; absent: untrimmed); a version 1
  file has no trims (the field is refused there)
- "bspline_curve" <-> bspline.BSplineCurve (points of dimension 2 or 3)
- "triangular_bezier" <-> triangular.TriangularBezier (imported when first needed)
- "bspline_scalar" <-> ScalarSpline below: a scalar B-spline function of one parameter
  (`degree` an integer, one knot vector, `values` a list) or two (`degree` [p, q], knots [ku, kv],
  `values` an nu x nv grid), e.g. a variable offset distance d(u, v):
  {"kind": "bspline_scalar", "name": "d", "degree": [1, 1], "knots": [[0,0,1,1], [0,0,1,1]],
   "values": [[0.1, 0.2], [0.1, 0.3]], "meta": {}}

Fields other than those of docs/DESIGN.md are refused (a misspelt "weight" would otherwise be
silently ignored); `name` defaults to "<kind>.<index>", `weights` to None and `meta` to {}.
`meta["source"]` is a list of names; read it with source_names (an older file's single name
counts as one).

Reading refuses a bad file with an InputError whose message starts with the entity
("entity 2: body: field 'knots[0] (u)' has decreasing knots"), before any work: JSON nested
deeper than MAX_DEPTH levels (the format needs 6; Python's decoder would hit its recursion
limit), an integer literal too long for a double (it reads as infinite and is refused as such),
`true` / `false` where a number belongs (Python would read them as 1 / 0), knot vectors whose
range is outside KNOT_RANGE or with a span below KNOT_RESOLUTION of their size, weights whose
largest / smallest ratio is beyond MAX_WEIGHT_RATIO. Weights of one extreme scale (all about
1e-300, or 1e300) are scaled by a power of two to about 1 as they are read: a rational spline is
unchanged when all its weights are scaled by one factor, and its arithmetic stays in range.
Writing puts one entity per line and every float with repr(), the shortest text that reads back
to the same double, so write -> read -> write gives identical text and identical numbers; files
are written through write_atomic (a temporary file in the same folder renamed into place), so a
failed write leaves no partial file.
"""
from __future__ import annotations

import contextlib
import json
import os
import re
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, TypeAlias

import numpy as np

from ..splines.bspline import BSplineCurve, BSplineSurface, TensorSpline
from ..errors import InputError
from .trims import check_loops
from ..splines.types import ArrayLike, Derivatives, Interval, Rectangle, Values

if TYPE_CHECKING:  # imported where first needed (_read_triangular)
    from ..splines.triangular import TriangularBezier

FORMAT = "offset-inspector"
VERSION = 2  # written; read: VERSIONS
VERSIONS = (1, 2)
TRIM_CURVE_FIELDS = ("degree", "knots", "points", "weights")
TOP_LEVEL_FIELDS = ("format", "version", "entities")
MAX_DEPTH = 64  # JSON nesting levels read (a surface's points are 6 deep, meta rarely more)
MAX_INTEGER_DIGITS = 20  # longer integer literals are read as floats (inf beyond 1.8e308)
MAX_WEIGHT_RATIO = 1e50  # largest / smallest weight of one spline (rational arithmetic takes
# products of a few weights: 1e50 ** 4 stays far inside float64)
KNOT_RANGE = (1e-30, 1e30)  # the range of a knot vector, last - first
KNOT_RESOLUTION = 1e-12  # the shortest non-empty knot span, relative to the knots' size
WEIGHT_SCALE_RANGE = (2.0 ** -64, 2.0 ** 64)  # weights all inside are kept as they are


class NonFiniteResult(InputError):
    """A result to be written holds NaN or infinite values: the computation left the range of
    double precision (its input was in range but too extreme for it)."""


class ScalarSpline:
    """A scalar (non-rational) B-spline function of one parameter or of two (tensor product).

    degree: int, knots: one knot vector, values: (n,); or degree: (p, q), knots: (ku, kv),
    values: (nu, nv). `spline` is the function as a 1-D spline (BSplineCurve with points (n, 1)
    or TensorSpline with points (nu, nv, 1)): it validates the knots and evaluates.
    """

    kind = "bspline_scalar"

    def __init__(self, degree: int | Sequence[int], knots: ArrayLike | Sequence[ArrayLike],
                 values: ArrayLike, name: str = "scalar", meta: dict | None = None) -> None:
        self.name = str(name)
        self.values = np.asarray(values, dtype=float)
        self.meta = dict(meta or {})
        self.parametric_dim = 1 if np.ndim(degree) == 0 else 2
        degrees = (degree,) if self.parametric_dim == 1 else tuple(degree)
        self._check_values(degrees)
        kind = BSplineCurve if self.parametric_dim == 1 else TensorSpline
        self.spline = kind(degree, knots, self.values[..., None], name=name)
        self.degree = self.spline.degree
        self.knots = self.spline.knots

    def _check_values(self, degrees):
        if self.values.ndim != self.parametric_dim:
            raise InputError(f"{self.name}: field 'values' must be a {self.parametric_dim}-D "
                             f"array to match the degree, got shape {self.values.shape}")
        if not np.all(np.isfinite(self.values)):
            raise InputError(f"{self.name}: field 'values' holds NaN or infinite values")
        for axis, degree in enumerate(degrees):
            if self.values.shape[axis] < int(degree) + 1:
                raise InputError(f"{self.name}: field 'values' needs at least degree + 1 = "
                                 f"{int(degree) + 1} values along axis {axis}")

    @property
    def domain(self) -> Interval | Rectangle:
        return self.spline.domain

    def derivatives(self, u: ArrayLike, v: ArrayLike | None = None, order: int = 1,
                    grid: bool = False) -> Derivatives:
        """Value and derivatives: (order+1, m) of a curve, (order+1, order+1, ...) of a surface."""
        if self.parametric_dim == 1:
            return self.spline.derivatives(u, order)[..., 0]
        return self.spline.derivatives(u, v, order, grid)[..., 0]

    def evaluate(self, u: ArrayLike, v: ArrayLike | None = None, grid: bool = False) -> Values:
        ders = self.derivatives(u, v, 0, grid)
        return ders[0] if self.parametric_dim == 1 else ders[0, 0]

    def __repr__(self):
        return f"ScalarSpline({self.name!r}, degree={self.degree}, values={self.values.shape})"


# ---------------------------------------------------------------------------------- reading

_FROM_FIELD = object()  # numbers(): read the named field itself


# the kinds above
Entity: TypeAlias = "BSplineCurve | BSplineSurface | TriangularBezier | ScalarSpline"


class _Entity:
    """One raw entity (a dict from JSON) with typed, validated access to its fields."""

    def __init__(self, index, raw):
        if not isinstance(raw, dict):
            raise InputError(f"entity {index}: must be a JSON object, got {type(raw).__name__}")
        self.raw = raw
        name = raw.get("name", f"{raw.get('kind', 'entity')}.{index}")
        if not isinstance(name, str):
            raise InputError(f"entity {index}: field 'name' must be a string, got {name!r}")
        self.name = name
        self.label = f"entity {index}: {name}"

    def fail(self, field, problem):
        raise InputError(f"{self.label}: field '{field}' {problem}")

    def check_fields(self, required, optional):
        missing = [f for f in required if f not in self.raw]
        if missing:
            self.fail(missing[0], "is missing")
        unknown = sorted(set(self.raw) - set(required) - set(optional) - {"kind", "name"})
        if unknown:
            self.fail(unknown[0], f"is not a field of kind '{self.raw['kind']}'")

    def integer(self, field, value, minimum):
        if isinstance(value, bool):
            self.fail(field, f"must be an integer, got {json.dumps(value)}")
        if isinstance(value, float) and not np.isfinite(value):
            self.fail(field, "must be an integer, got a number beyond the range of a double")
        if not isinstance(value, int):
            self.fail(field, f"must be an integer, got {_short(value)}")
        if value < minimum:
            self.fail(field, f"must be at least {minimum}, got {value}")
        return value

    def degree(self, count):
        """`degree` as an int (count 1) or a list of `count` ints, each at least 1."""
        value = self.raw["degree"]
        if count == 1:
            return self.integer("degree", value, 1)
        if not isinstance(value, list) or len(value) != count:
            self.fail("degree", f"must be a list of {count} integers, got {value!r}")
        return tuple(self.integer(f"degree[{i}]", d, 1) for i, d in enumerate(value))

    def numbers(self, field, ndim, what, width=None, value=_FROM_FIELD, integer=False):
        """A finite numeric array of `ndim` dimensions (last one `width` long if given): the
        entity's field `field`, or `value` (a part of a field, named `field` in messages)."""
        value = self.raw[field] if value is _FROM_FIELD else value
        try:
            arr = np.array(value)
        except ValueError:
            self.fail(field, f"must be {what}: its rows have different lengths")
        if arr.dtype.kind == "b" or (arr.dtype.kind in "iuf" and _first_boolean(value)):
            where = _first_boolean(value)
            at = f" at {list(where[0])}" if where[0] else ""
            self.fail(field, f"holds {json.dumps(where[1])}{at}: a number is needed (JSON true /"
                             " false are not numbers)")
        kinds = "iu" if integer else "iuf"
        if arr.dtype.kind not in kinds or arr.ndim != ndim or (width and arr.shape[-1] != width):
            self.fail(field, f"must be {what}, got an array of shape {arr.shape} and type "
                             f"{'text or mixed' if arr.dtype.kind in 'OUS' else arr.dtype}")
        if not np.all(np.isfinite(arr)):
            self.fail(field, "holds NaN or infinite values (or a number beyond the range of a "
                             "double, about 1.8e308)")
        return arr if integer else arr.astype(float)

    def knot_vectors(self, count):
        value = self.raw["knots"]
        if count == 1:
            return self.knot_scale("knots", self.numbers("knots", 1, "a list of numbers"))
        if not isinstance(value, list) or len(value) != count:
            self.fail("knots", f"must be a list of {count} knot vectors")
        return tuple(self.knot_scale(f"knots[{i}]", self.numbers(f"knots[{i}]", 1,
                                                                 "a list of numbers", value=k))
                     for i, k in enumerate(value))

    def knot_scale(self, field, knots):
        """Knots the computation can resolve: their range within KNOT_RANGE (derivatives scale
        with its inverse: 1e-300 overflows their squares), every non-empty span at least
        KNOT_RESOLUTION of the knots' size (closer knots are one knot numerically, and make
        the fits' systems singular). Order and counts are the spline's own checks."""
        if knots.size < 2 or np.any(np.diff(knots) < 0):
            return knots
        low, high = float(knots[0]), float(knots[-1])
        span = high - low
        if span > 0 and not KNOT_RANGE[0] <= span <= KNOT_RANGE[1]:
            self.fail(field, f"spans [{low:.3g}, {high:.3g}], a range of {span:.3g}: it must be "
                             f"within [{KNOT_RANGE[0]:g}, {KNOT_RANGE[1]:g}] to compute with "
                             "(rescale the knots: an affine change leaves the shape unchanged)")
        steps = np.diff(knots)
        size = max(span, float(np.abs(knots).max()))
        close = np.flatnonzero((steps > 0) & (steps < KNOT_RESOLUTION * size))
        if close.size:
            i = int(close[0])
            a, b = float(knots[i]), float(knots[i + 1])  # numpy 2 writes np.float64(x) else
            self.fail(field, f"has knots {a!r} and {b!r} only {steps[i]:.3g} "
                             f"apart, below {KNOT_RESOLUTION:g} of the knots' size {size:.3g}: "
                             "make them one (repeated) knot or move them apart")
        return knots

    def optional_weights(self, ndim, what):
        """The weights, scaled by a power of two to about 1 when all are of one extreme scale
        (the spline is unchanged); refused when positive weights span more than
        MAX_WEIGHT_RATIO (non-positive ones are refused by the spline itself)."""
        if "weights" not in self.raw:
            return None
        weights = self.numbers("weights", ndim, what)
        if weights.size == 0 or not np.all(weights > 0):
            return weights
        low, high = float(weights.min()), float(weights.max())
        if high / low > MAX_WEIGHT_RATIO:  # (low > 0: the ratio is inf at most, never NaN)
            ratio = f"{high / low:.3g}" if np.isfinite(high / low) else "beyond 1e308"
            self.fail("weights", f"spans {low:.3g} to {high:.3g}, a ratio of {ratio}: "
                                 f"at most {MAX_WEIGHT_RATIO:g} can be computed with in double "
                                 "precision (the ratio is what shapes the spline: bring the "
                                 "weights closer)")
        if WEIGHT_SCALE_RANGE[0] <= low and high <= WEIGHT_SCALE_RANGE[1]:
            return weights
        exponent = -round((np.log2(low) + np.log2(high)) / 2)
        return np.ldexp(weights, exponent)  # exact: a power of two

    def meta(self):
        meta = self.raw.get("meta", {})
        if not isinstance(meta, dict):
            self.fail("meta", f"must be a JSON object, got {type(meta).__name__}")
        _check_finite_json(meta, lambda: self.fail("meta", "holds NaN or infinite values"))
        return meta


def _short(value, limit=60):
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _first_boolean(value, at=()):
    """(index path, the boolean) of the first true / false in a nested list, else None."""
    if value is True or value is False:
        return at, value
    if isinstance(value, list):
        if value and not isinstance(value[0], list):  # a row: one scan, no recursion
            for i, item in enumerate(value):
                if item is True or item is False:
                    return at + (i,), item
            return None
        for i, item in enumerate(value):
            found = _first_boolean(item, at + (i,))
            if found:
                return found
    return None


def _check_finite_json(value, on_fail):
    """Walk a (small) JSON value: Python's json reads NaN/Infinity literals, the format does not."""
    if isinstance(value, float) and not np.isfinite(value):
        on_fail()
    children = value.values() if isinstance(value, dict) else value
    for child in children if isinstance(value, (dict, list)) else ():
        _check_finite_json(child, on_fail)


class _Part(_Entity):
    """A JSON object inside an entity's field (a trimming curve): the same typed access, its
    messages naming the entity and the field path (`trims[0][2].knots`)."""

    def __init__(self, parent, prefix, raw):
        self.raw, self.parent, self.prefix = raw, parent, prefix
        self.name, self.label = parent.name, parent.label

    def fail(self, field, problem):
        self.parent.fail(f"{self.prefix}.{field}", problem)


def _read_trims(e, surface):
    """The surface's trimming loops (version 2): closed, inside the domain (formats.trims)."""
    value = e.raw["trims"]
    if not isinstance(value, list) or not all(isinstance(loop, list) and loop for loop in value):
        e.fail("trims", "must be a list of loops (the outer first), each a non-empty list of "
                        "2-D curves")
    loops = []
    for i, loop in enumerate(value):
        curves = []
        for j, raw in enumerate(loop):
            field = f"trims[{i}][{j}]"
            if not isinstance(raw, dict):
                e.fail(field, f"must be a JSON object (a 2-D curve), got {type(raw).__name__}")
            part = _Part(e, field, raw)
            missing = [f for f in TRIM_CURVE_FIELDS[:3] if f not in raw]
            if missing:
                part.fail(missing[0], "is missing")
            unknown = sorted(set(raw) - set(TRIM_CURVE_FIELDS))
            if unknown:
                part.fail(unknown[0], "is not a field of a trimming curve")
            points = part.numbers("points", 2, "a list of [u, v] points", width=2)
            curves.append(BSplineCurve(part.degree(1), part.knot_vectors(1), points,
                                       part.optional_weights(1, "a list of numbers"),
                                       f"{e.name}.{field}"))
        loops.append(curves)
    check_loops(surface, loops)
    return loops


def _read_surface(e):
    e.check_fields(("degree", "knots", "points"), ("weights", "trims", "meta"))
    surface = BSplineSurface(e.degree(2), e.knot_vectors(2),
                             e.numbers("points", 3, "an nu x nv grid of [x, y, z] points",
                                       width=3),
                             e.optional_weights(2, "an nu x nv grid of numbers"), e.name,
                             e.meta())
    if "trims" in e.raw:
        surface.trims = _read_trims(e, surface)
    return surface


def _read_curve(e):
    e.check_fields(("degree", "knots", "points"), ("weights", "meta"))
    points = e.numbers("points", 2, "a list of [x, y, z] or [x, y] points")
    if points.shape[1] not in (2, 3):
        e.fail("points", f"must hold 2-D or 3-D points, got {points.shape[1]}-D")
    return BSplineCurve(e.degree(1), e.knot_vectors(1), points,
                        e.optional_weights(1, "a list of numbers"), e.name, e.meta())


def _read_scalar(e):
    e.check_fields(("degree", "knots", "values"), ("meta",))
    count = 1 if not isinstance(e.raw["degree"], list) else 2
    what = "a list of numbers" if count == 1 else "an nu x nv grid of numbers"
    return ScalarSpline(e.degree(count), e.knot_vectors(count), e.numbers("values", count, what),
                        e.name, e.meta())


def _read_triangular(e):
    """Index triples, counts and trim polynomials are checked by TriangularBezier itself."""
    from ..splines.triangular import TriangularBezier
    e.check_fields(("degree", "indices", "points"), ("weights", "trim", "meta"))
    trim = e.raw.get("trim")
    if trim is not None and (not isinstance(trim, dict) or set(trim) != {"inequalities"}):
        e.fail("trim", 'must be {"inequalities": [{"indices": [...], "coeffs": [...]}, ...]}')
    return TriangularBezier(e.degree(1),
                            e.numbers("indices", 2, "a list of [i, j, k] index triples", width=3,
                                      integer=True),
                            e.numbers("points", 2, "a list of [x, y, z] points", width=3),
                            e.optional_weights(1, "a list of numbers"), trim, e.name, e.meta())


READERS = {"bspline_surface": _read_surface, "bspline_curve": _read_curve,
           "triangular_bezier": _read_triangular, "bspline_scalar": _read_scalar}


def _read_entity(index, raw):
    entity = _Entity(index, raw)
    kind = raw.get("kind")
    if not isinstance(kind, str) or kind not in READERS:
        entity.fail("kind", f"is {kind!r}, expected one of {', '.join(READERS)}")
    try:
        return READERS[kind](entity)
    except InputError as err:
        if str(err).startswith(entity.label):
            raise
        raise InputError(f"entity {index}: {err}") from None


_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"')
_BRACKET_STEP = np.zeros(256, dtype=np.int8)
_BRACKET_STEP[[ord("["), ord("{")]] = 1
_BRACKET_STEP[[ord("]"), ord("}")]] = -1


def nesting_depth(text: str) -> int:
    """How deep the brackets of a JSON text nest (strings left out), without recursion: about
    0.1 s for 10 MB."""
    codes = np.frombuffer(_STRING.sub('""', text).encode("utf-8", "replace"), dtype=np.uint8)
    steps = _BRACKET_STEP[codes]
    steps = steps[np.flatnonzero(steps)]
    return int(np.cumsum(steps, dtype=np.int64).max()) if steps.size else 0


def _parse_int(digits):
    """A JSON integer: an int when short, else a float (inf beyond a double's range: refused
    by the field reading it), never Python's 4300-digit limit."""
    return int(digits) if len(digits) <= MAX_INTEGER_DIGITS else float(digits)


def loads(text: str) -> list[Entity]:
    """Entities from the text of an exchange file; InputError for anything the format refuses."""
    depth = nesting_depth(text)
    if depth > MAX_DEPTH:
        raise InputError(f"the JSON is nested {depth} levels deep, at most {MAX_DEPTH} are read "
                         "(an exchange file needs 6): not an exchange file")
    try:
        doc = json.loads(text, parse_int=_parse_int)
    except json.JSONDecodeError as err:
        raise InputError(f"not JSON: {err.msg} at line {err.lineno} column {err.colno}") from None
    except RecursionError:  # (nesting_depth counts first; this is the last net)
        raise InputError("the JSON is nested too deep to read: not an exchange file") from None
    if not isinstance(doc, dict):
        raise InputError("the top level must be a JSON object with 'format', 'version', 'entities'")
    if doc.get("format") != FORMAT:
        raise InputError(f"field 'format' must be {FORMAT!r}, got {doc.get('format')!r}")
    version = doc.get("version")
    if isinstance(version, bool) or version not in VERSIONS:
        raise InputError(f"field 'version' must be one of {', '.join(map(str, VERSIONS))}, "
                         f"got {version!r}")
    unknown = sorted(set(doc) - set(TOP_LEVEL_FIELDS))
    if unknown:
        raise InputError(f"field {unknown[0]!r} is not a top-level field of the format")
    entities = doc.get("entities")
    if not isinstance(entities, list):
        raise InputError("field 'entities' must be a list")
    if version == 1:
        for i, raw in enumerate(entities):
            if isinstance(raw, dict) and "trims" in raw:
                _Entity(i, raw).fail("trims", "needs version 2 (this file says version 1)")
    return [_read_entity(i, raw) for i, raw in enumerate(entities)]


def read(path: str | os.PathLike) -> list[Entity]:
    """Entities of the exchange file at `path`; messages start with the path."""
    try:
        with open(path, encoding="utf-8-sig") as handle:  # tolerate a byte-order mark
            text = handle.read()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    try:
        return loads(text)
    except InputError as err:
        raise InputError(f"{path}: {err}") from None


# ---------------------------------------------------------------------------------- writing

def _triangle_fields(tri):
    fields = {"degree": int(tri.degree), "indices": tri.indices.tolist(),
              "points": tri.points.tolist()}
    if tri.weights is not None:
        fields["weights"] = tri.weights.tolist()
    if tri.trim:
        fields["trim"] = {"inequalities": [poly.to_json() for poly in tri.trim]}
    return fields


def _spline_fields(spline, control="points"):
    surface = isinstance(spline.knots, tuple)
    fields = {"degree": list(spline.degree) if surface else int(spline.degree),
              "knots": [k.tolist() for k in spline.knots] if surface else spline.knots.tolist(),
              control: getattr(spline, control).tolist()}
    if getattr(spline, "weights", None) is not None:
        fields["weights"] = spline.weights.tolist()
    return fields


def _surface_fields(surface):
    fields = _spline_fields(surface)
    trims = getattr(surface, "trims", None)
    if trims:
        fields["trims"] = [[_spline_fields(curve) for curve in loop] for loop in trims]
    return fields


WRITERS = {"bspline_surface": _surface_fields, "bspline_curve": _spline_fields,
           "bspline_scalar": lambda s: _spline_fields(s, "values"),
           "triangular_bezier": _triangle_fields}


def _json_default(value):
    """numpy scalars and arrays (in meta) as plain JSON values."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} cannot be written as JSON")


def _dump_field(label, field, value):
    try:
        return json.dumps(value, allow_nan=False, default=_json_default)
    except ValueError:
        raise NonFiniteResult(f"{label}: field '{field}' holds NaN or infinite values") from None
    except TypeError as err:
        raise InputError(f"{label}: field '{field}': {err}") from None


def _dump_entity(index, entity):
    kind = getattr(entity, "kind", None)
    label = f"entity {index}: {getattr(entity, 'name', '?')}"
    if kind not in WRITERS:
        raise InputError(f"{label}: cannot write {type(entity).__name__} (kind {kind!r})")
    fields = {"kind": kind, "name": str(entity.name), **WRITERS[kind](entity),
              "meta": dict(entity.meta)}
    return "{" + ", ".join(f"{json.dumps(k)}: {_dump_field(label, k, v)}"
                           for k, v in fields.items()) + "}"


def dumps(entities: Iterable[Entity]) -> str:
    """The exchange-file text of `entities`: one entity per line, floats written exactly."""
    body = ",\n".join(_dump_entity(i, e) for i, e in enumerate(entities))
    head = f'{{"format": "{FORMAT}", "version": {VERSION}, "entities": ['
    return f"{head}\n{body}\n]}}\n" if body else f"{head}]}}\n"


def write(path: str | os.PathLike, entities: Iterable[Entity]) -> None:
    """Write `entities` to `path` (UTF-8, write_atomic); InputError if they cannot be written
    (NonFiniteResult when they hold NaN or infinite values: nothing is written then)."""
    write_atomic(path, dumps(entities))


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """A temporary path in the folder of `path` (same suffix) for the body of a with statement
    to write; renamed into place when the body succeeds, removed when it fails. An OSError
    (no such folder, a file-size limit, a full disk) becomes an InputError naming `path`."""
    path = os.fspath(path)
    if not path:
        raise InputError("an empty output file name")
    folder, name = os.path.split(path)
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{name}.",
                                             suffix=f".tmp{os.path.splitext(name)[1]}",
                                             dir=folder or ".")
        os.close(handle)
    except OSError as err:
        raise InputError(f"{path}: cannot write: {err.strerror or err}") from None
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except OSError as err:
        raise InputError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(temporary)  # (gone once renamed)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write text (UTF-8) or bytes to `path` through atomic_path: the whole file or none."""
    payload = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_path(path) as temporary:
        with open(temporary, "wb") as handle:
            handle.write(payload)
            handle.flush()
            os.fsync(handle.fileno())


def source_names(entity: Entity) -> list[str]:
    """The names of the entities `entity` was made from: its meta "source", a list of names
    (docs/DESIGN.md); a file written before sources were lists holds one plain name, read as
    [name]."""
    source = entity.meta.get("source", [])
    names = [source] if isinstance(source, str) else source
    if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
        raise InputError(f"{entity.name}: meta 'source' must be a list of entity names, "
                         f"got {source!r}")
    return list(names)
