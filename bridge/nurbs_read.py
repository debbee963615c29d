"""Blender SURFACE / CURVE objects -> engine B-spline surfaces and curves, in world space.

Every spline becomes one entity, rebuilt with Blender's own knot rules (core.formats.blender_knots):
NURBS splines exactly as Blender evaluates them (cyclic directions unwrapped), Bezier splines
as piecewise cubic B-splines (knots of multiplicity 3), poly splines as degree-1 B-splines.
The object's matrix_world is applied to the Euclidean control points (weights stay, so a
rational spline stays the same rational spline in world space).

The exact data also lives on the object (`store` / `load`): a custom property holding the
exchange-format JSON, so later operators and saved .blend files have it.

Source state: `shape_fingerprint` (a hash of the splines' control points and weights, handles,
point counts, orders and knot modes) is stored with the data of a SURFACE / CURVE object, and
`source_state` (the shape's hash, or a mesh's stored data, with the matrix_world) on every
inspection mesh made from it (bridge.inspection). Stored data whose object was edited or moved
since is outdated (`stored_data_outdated`): `load` then reads the splines again (or moves the
data: a move alone keeps it exact, trims and all), and `reconvert_stale` stores that for the
operators.
"""
import hashlib

import numpy as np

from ..core.formats import exchange
from ..core.formats.blender_knots import KnotMode
from ..core.splines.bspline import BSplineCurve, BSplineSurface
from ..core.errors import InputError

PROPERTY = "offset_inspector_data"
PLACEMENT_PROPERTY = "offset_inspector_placement"  # matrix_world (16 floats) when stored
OWNER_PROPERTY = "offset_inspector_owner"          # the object's name when stored
SHAPE_PROPERTY = "offset_inspector_shape"          # shape_fingerprint when stored
CONVERTIBLE_TYPES = ("SURFACE", "CURVE")


def entities_from_object(obj):
    """One engine entity per spline of a SURFACE or CURVE object, in world space.

    Named `<object name>` when the object has one spline, `<object name>.<index>` otherwise.
    InputError (naming object, spline and reason) for a spline Blender cannot evaluate.
    """
    if obj.type not in CONVERTIBLE_TYPES:
        raise InputError(f"{obj.name}: a {obj.type} object has no NURBS splines "
                         f"(select SURFACE or CURVE objects)")
    splines = list(obj.data.splines)
    if not splines:
        raise InputError(f"{obj.name}: the object has no splines")
    matrix = np.array(obj.matrix_world, dtype=float)
    entities = []
    for index, spline in enumerate(splines):
        name = obj.name if len(splines) == 1 else f"{obj.name}.{index}"
        entities.append(_entity_from_spline(obj, spline, index, name, matrix))
    return entities


def _entity_from_spline(obj, spline, index, name, matrix):
    where = f"{obj.name}: spline {index}"
    readers = {"NURBS": _nurbs, "BEZIER": _bezier, "POLY": _poly}
    if spline.type not in readers:
        raise InputError(f"{where}: spline type {spline.type} cannot be converted")
    try:
        return readers[spline.type](obj, spline, where, name, matrix)
    except InputError as err:
        if str(err).startswith(where):
            raise
        raise InputError(f"{where}: {err}") from None


def _to_world(matrix, points):
    return points @ matrix[:3, :3].T + matrix[:3, 3]


def _nurbs(obj, spline, where, name, matrix):
    count_v = spline.point_count_v if obj.type == "SURFACE" else 1
    is_surface = count_v > 1
    mode_u = KnotMode(spline.point_count_u, spline.order_u, spline.use_endpoint_u,
                      spline.use_bezier_u, spline.use_cyclic_u)
    modes = [mode_u]
    if is_surface:
        modes.append(KnotMode(count_v, spline.order_v, spline.use_endpoint_v,
                              spline.use_bezier_v, spline.use_cyclic_v))
    for axis, mode in zip("UV", modes):
        problem = mode.problem(axis if is_surface else None, curve_object=obj.type == "CURVE")
        if problem:
            raise InputError(f"{where}: Blender cannot evaluate it in {axis}: {problem} "
                             f"(points {mode.count}, order {mode.order})")
    co = np.zeros(len(spline.points) * 4)
    spline.points.foreach_get("co", co)
    # spline.points runs u fastest: index v * point_count_u + u.
    grid = co.reshape(count_v, mode_u.count, 4).transpose(1, 0, 2)
    points, weights = _to_world(matrix, grid[..., :3]), grid[..., 3]
    meta = {"source": [obj.name], "blender": _mode_meta(modes, spline)}
    if not is_surface:
        wrap = mode_u.wrap_indices()
        return BSplineCurve(mode_u.degree, mode_u.knots(), points[wrap, 0],
                            _weights_or_none(weights[wrap, 0]), name, meta)
    wu, wv = mode_u.wrap_indices(), modes[1].wrap_indices()
    return BSplineSurface((mode_u.degree, modes[1].degree), (mode_u.knots(), modes[1].knots()),
                          points[np.ix_(wu, wv)], _weights_or_none(weights[np.ix_(wu, wv)]),
                          name, meta)


def _mode_meta(modes, spline):
    """The Blender knot modes and resolutions the entity came from (for the record)."""
    meta = {}
    for axis, mode in zip("uv", modes):
        meta[axis] = {"order": mode.order, "endpoint": mode.endpoint, "bezier": mode.bezier,
                      "cyclic": mode.cyclic,
                      "resolution": getattr(spline, f"resolution_{axis}")}
    return meta


def _weights_or_none(weights):
    """Blender's rule (BKE_nurb_makeFaces): rational only if some weight differs from 1."""
    return None if np.all(weights == 1.0) else np.array(weights, dtype=float)


def _bezier(obj, spline, where, name, matrix):
    """A Bezier spline: segment i is the cubic (P_i, right_i, left_i+1, P_i+1), exactly."""
    count = len(spline.bezier_points)
    if count < 2:
        raise InputError(f"{where}: Blender cannot evaluate it: At least two points required")
    fields = {}
    for field in ("co", "handle_left", "handle_right"):
        flat = np.zeros(count * 3)
        spline.bezier_points.foreach_get(field, flat)
        fields[field] = _to_world(matrix, flat.reshape(count, 3))
    segments = count if spline.use_cyclic_u else count - 1
    ends = np.arange(segments + 1) % count
    # Control polygon P0 R0 L1 P1 R1 L2 P2 ...: 3 points per segment plus the last end point.
    polygon = np.empty((3 * segments + 1, 3))
    polygon[0::3] = fields["co"][ends]
    polygon[1::3] = fields["handle_right"][ends[:-1]]
    polygon[2::3] = fields["handle_left"][ends[1:]]
    # Piecewise Bezier knots: 0 x4, 1 x3, ..., segments x4 (segment i on [i, i + 1]).
    knots = np.concatenate([[0.0], np.repeat(np.arange(segments + 1, dtype=float), 3), [segments]])
    return BSplineCurve(3, knots, polygon, None, name,
                        {"source": [obj.name], "blender": {"bezier_segments": segments}})


def _poly(obj, spline, where, name, matrix):
    """A poly spline: the polyline through its points, closed when cyclic (degree 1)."""
    count = len(spline.points)
    if count < 2:
        raise InputError(f"{where}: Blender cannot evaluate it: At least two points required")
    co = np.zeros(count * 4)
    spline.points.foreach_get("co", co)
    points = _to_world(matrix, co.reshape(count, 4)[:, :3])
    if spline.use_cyclic_u:
        points = np.vstack([points, points[:1]])
    n = len(points)
    knots = np.concatenate([[0.0], np.arange(n, dtype=float), [n - 1.0]])
    return BSplineCurve(1, knots, points, None, name, {"source": [obj.name]})


def store(obj, entities):
    """Keep the exact data on the object as the exchange-format JSON text, with the object's
    placement (matrix_world), name and (a SURFACE / CURVE object) shape_fingerprint at this
    moment: `load` gives the data where and as what the object is when it is read (moved, or
    a duplicate carrying the copied properties; its splines read again when edited since)."""
    obj[PROPERTY] = exchange.dumps(entities)
    obj[PLACEMENT_PROPERTY] = [float(x) for row in obj.matrix_world for x in row]
    obj[OWNER_PROPERTY] = obj.name
    if obj.type in CONVERTIBLE_TYPES:
        obj[SHAPE_PROPERTY] = shape_fingerprint(obj)
    elif SHAPE_PROPERTY in obj:
        del obj[SHAPE_PROPERTY]


SPLINE_FLAGS = ("type", "point_count_u", "point_count_v", "order_u", "order_v", "use_endpoint_u",
                "use_endpoint_v", "use_bezier_u", "use_bezier_v", "use_cyclic_u", "use_cyclic_v")


def shape_fingerprint(obj):
    """A hash of what a SURFACE / CURVE object's exact entities are made from, in its own
    space: per spline its type, counts, orders and knot-mode flags, its points' co (x, y, z,
    w) or a Bezier spline's points and handles; "" for any other object."""
    if obj.type not in CONVERTIBLE_TYPES:
        return ""
    digest = hashlib.sha256(obj.type.encode())
    for spline in obj.data.splines:
        digest.update(repr([getattr(spline, flag, None) for flag in SPLINE_FLAGS]).encode())
        if spline.type == "BEZIER":
            fields, points = ("co", "handle_left", "handle_right"), spline.bezier_points
        else:
            fields, points = ("co",), spline.points
        for field in fields:
            width = 4 if field == "co" and spline.type != "BEZIER" else 3
            values = np.zeros(len(points) * width, dtype=np.float32)
            points.foreach_get(field, values)
            digest.update(values.tobytes())
    return digest.hexdigest()


def source_state(obj):
    """The state an inspection mesh of `obj` is made from: its shape (shape_fingerprint; for an
    object without splines its stored data) with its matrix_world, as one hash."""
    shape = shape_fingerprint(obj) if obj.type in CONVERTIBLE_TYPES else str(obj.get(PROPERTY))
    digest = hashlib.sha256(shape.encode())
    digest.update(np.array(obj.matrix_world, dtype=np.float64).tobytes())
    return digest.hexdigest()


def _shape_changed(obj):
    stored = obj.get(SHAPE_PROPERTY)
    return (obj.type in CONVERTIBLE_TYPES and isinstance(stored, str)
            and stored != shape_fingerprint(obj))


def _moved(obj):
    stored = obj.get(PLACEMENT_PROPERTY)
    return stored is not None and not np.array_equal(
        np.array(list(stored), dtype=float), np.array(obj.matrix_world, dtype=float).ravel())


def stored_data_outdated(obj):
    """A SURFACE / CURVE object whose stored data no longer is what its splines and placement
    give: edited (shape_fingerprint) or moved since it was stored (data stored before the
    shape was kept counts as edited only when moved)."""
    return (obj.type in CONVERTIBLE_TYPES and obj.get(PROPERTY) is not None
            and (_shape_changed(obj) or _moved(obj)))


def reconvert_stale(objects):
    """Store again the data of those `objects` whose stored data is outdated
    (stored_data_outdated), as `load` reads them now; their names in name order. InputError
    (nothing stored) for one that cannot be read."""
    stale = sorted((obj for obj in objects if stored_data_outdated(obj)), key=lambda o: o.name)
    fresh = [(obj, load(obj)) for obj in stale]
    for obj, entities in fresh:
        store(obj, entities)
    return [obj.name for obj in stale]


def exact_entities(obj):
    """The exact entities of an object, what every operator reading a selection works on: its
    stored data (Convert / Import / an offset result), else, for a SURFACE or CURVE object not
    converted yet, its splines read now (entities_from_object; the object is not changed and
    nothing is stored); None for any other object. InputError for stored data that is corrupt
    or a spline that cannot be converted."""
    entities = load(obj)
    if entities:
        return entities
    if obj.type in CONVERTIBLE_TYPES:
        return entities_from_object(obj)
    return None


def load(obj):
    """The entities stored on the object, or None when it holds none (InputError if corrupt):
    moved with the object since they were stored (its matrix_world then and now; the weights
    stay, so a rational spline stays exact) and named after it (a linked duplicate moved by +5
    is offset where it is, as itself); a SURFACE / CURVE object's splines read again
    (entities_from_object) when they were edited since (shape_fingerprint)."""
    text = obj.get(PROPERTY)
    if text is None:
        return None
    if _shape_changed(obj):
        return entities_from_object(obj)
    if not isinstance(text, str):
        raise InputError(f"{obj.name}: property '{PROPERTY}' is not JSON text")
    try:
        entities = exchange.loads(text)
    except InputError as err:
        raise InputError(f"{obj.name}: stored data: {err}") from None
    return _renamed(obj, _placed(obj, entities))


def _placed(obj, entities):
    stored = obj.get(PLACEMENT_PROPERTY)
    if stored is None:  # stored before placements were kept: as it was
        return entities
    before = np.array(list(stored), dtype=float).reshape(4, 4)
    now = np.array(obj.matrix_world, dtype=float)
    if np.array_equal(before, now):
        return entities
    if abs(np.linalg.det(before[:3, :3])) < 1e-300:
        raise InputError(f"{obj.name}: its data was stored while the object was scaled to "
                         f"zero; set its scale and convert it again")
    move = now @ np.linalg.inv(before)
    for entity in entities:
        points = np.asarray(entity.points, dtype=float)
        if points.shape[-1] == 3:
            entity.points = _to_world(move, points)
    return entities


def _renamed(obj, entities):
    owner = obj.get(OWNER_PROPERTY)
    if not isinstance(owner, str) or owner == obj.name:
        return entities
    for entity in entities:
        if entity.name == owner or entity.name.startswith(owner + "."):
            entity.name = obj.name + entity.name[len(owner):]
    return entities
