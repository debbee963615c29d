"""Rhino .3dm files (OpenNURBS archive, version 2 to 8) into engine entities, through rhino3dm.

rhino3dm (OpenNURBS, imported when `read` runs) reads the archive; this module maps the model
objects' geometry: ON_NurbsSurface -> BSplineSurface; ON_Brep faces -> one BSplineSurface
each (the face's surface in NURBS form, ON_Surface::GetNurbForm), with its loops as `trims`
(formats.trims, the outer loop first, ON_BrepLoop types outer / inner); ON_Extrusion through
its Brep form (walls and caps), other surfaces (plane, revolution, sum surfaces) through their
NURBS form; ON_NurbsCurve and the other curves (lines, arcs, polylines, polycurves) through
their NURBS form -> BSplineCurve. OpenNURBS stores the knot vector without its two
superfluous end knots (n + order - 2 values) and control points homogeneous (w x, w y, w z, w):
both are converted to the engine's complete knots and Euclidean points. A face with
ON_BrepFace::m_bRev (OrientationIsReversed) has u and v swapped (exact) so that S_u x S_v is
the face's normal. rhino3dm 8.35's Python API exposes no 2-D trim curves (mcneel/rhino3dm#701),
so the loops come from the 3-D edges: a face trimmed only by its surface's boundary
(ON_Brep::IsSurface of the face alone) is read untrimmed; a face on a plane (an affine surface:
degree 1, a parallelogram net, equal weights) gets its loops exactly, its edges' control points
mapped back by the plane's inverse affine map (weights unchanged); any other trimmed face is
skipped and counted in the report. A file written by `write` holds its trimmed surfaces
untrimmed with their loops as 2-D curves on TRIM_LAYER (TRIMS_NOTE): the reader puts them back
as the surface's trims (a loop with a curve missing skips the surface, counted). Units:
ON_3dmSettings::m_ModelUnitsAndTolerances. `write` maps the engine's entities back (below).
"""
from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..splines.bspline import BSplineCurve, BSplineSurface
from ..errors import InputError
from . import trims as trim_loops
from .cad import spline_problem
from .skips import Skip, Skipped, trimmed
from ..splines.types import Matrix, Parameters, Points

# ON::LengthUnitSystem names (rhino3dm.UnitSystem) -> (short name, metres per unit)
UNITS = {"Angstroms": ("angstrom", 1e-10), "Nanometers": ("nm", 1e-9), "Microns": ("um", 1e-6),
         "Millimeters": ("mm", 1e-3), "Centimeters": ("cm", 1e-2), "Decimeters": ("dm", 0.1),
         "Meters": ("m", 1.0), "Dekameters": ("dam", 10.0), "Hectometers": ("hm", 100.0),
         "Kilometers": ("km", 1e3), "Megameters": ("Mm", 1e6), "Gigameters": ("Gm", 1e9),
         "Microinches": ("uin", 2.54e-8), "Mils": ("mil", 2.54e-5), "Inches": ("in", 0.0254),
         "Feet": ("ft", 0.3048), "Yards": ("yd", 0.9144), "Miles": ("mi", 1609.344),
         "NauticalMiles": ("nmi", 1852.0), "PrinterPoints": ("pt", 0.0254 / 72),
         "PrinterPicas": ("pica", 0.0254 / 6)}
HEADER = b"3D Geometry File Format "
PLANE_TOLERANCE = 1e-12  # parallelogram / in-plane checks, relative to the plane's size


def _knots(knots, count, order):
    """OpenNURBS's knots (count + order - 2) as a complete vector (count + order)."""
    k = np.array([knots[i] for i in range(len(knots))], dtype=float)
    if len(k) != count + order - 2:
        raise Skip(f"{len(k)} knots for {count} control points of order {order} (OpenNURBS "
                    f"needs {count + order - 2})")
    return np.r_[k[0], k, k[-1]]


def _split_weights(homogeneous):
    """Euclidean points and weights (None when all are 1) of (..., 4) homogeneous points."""
    w = homogeneous[..., 3]
    if np.any(w <= 0):
        raise Skip("a control point with a weight that is not positive")
    points = homogeneous[..., :3] / w[..., None]
    return points, (None if np.all(w == 1.0) else w)


def surface_from(nurbs: Any, name: str) -> BSplineSurface:
    """An ON_NurbsSurface (rhino3dm.NurbsSurface) as a BSplineSurface."""
    cv = nurbs.Points
    nu, nv = cv.CountU, cv.CountV
    homogeneous = np.empty((nu, nv, 4))
    for i in range(nu):
        for j in range(nv):
            p = cv.GetControlPoint(i, j)
            homogeneous[i, j] = (p.X, p.Y, p.Z, p.W)
    if not nurbs.IsRational:
        homogeneous[..., 3] = 1.0
    points, weights = _split_weights(homogeneous)
    knots = (_knots(nurbs.KnotsU, nu, nurbs.OrderU), _knots(nurbs.KnotsV, nv, nurbs.OrderV))
    return BSplineSurface((nurbs.OrderU - 1, nurbs.OrderV - 1), knots, points, weights, name)


def curve_from(nurbs: Any, name: str, dimension: int = 3) -> BSplineCurve:
    """An ON_NurbsCurve as a BSplineCurve (its first `dimension` coordinates)."""
    cv = nurbs.Points
    homogeneous = np.array([(p.X, p.Y, p.Z, p.W) for p in (cv[i] for i in range(len(cv)))])
    if not nurbs.IsRational:
        homogeneous[:, 3] = 1.0
    points, weights = _split_weights(homogeneous)
    knots = _knots(nurbs.Knots, len(homogeneous), nurbs.Order)
    return BSplineCurve(nurbs.Order - 1, knots, points[:, :dimension], weights, name)


def affine_map(surface: BSplineSurface) -> tuple[Points, Matrix, Parameters] | None:
    """(origin, M 3x2, (u0, v0)) when the surface is a plane parametrised affinely (degree 1,
    a parallelogram net, equal weights): S(u, v) = origin + M (u - u0, v - v0); else None."""
    if surface.degree != (1, 1) or surface.shape != (2, 2):
        return None
    if surface.weights is not None and np.ptp(surface.weights) > 0:
        return None
    p = surface.points
    size = np.linalg.norm(np.ptp(p.reshape(-1, 3), axis=0)) or 1.0
    if np.linalg.norm(p[1, 1] - p[1, 0] - p[0, 1] + p[0, 0]) > PLANE_TOLERANCE * size:
        return None
    (u0, u1), (v0, v1) = surface.domain
    m = np.column_stack([(p[1, 0] - p[0, 0]) / (u1 - u0), (p[0, 1] - p[0, 0]) / (v1 - v0)])
    return p[0, 0], m, np.array([u0, v0])


def _plane_loop(loop, brep, plane, size):
    """The loop's trims as 2-D curves: each edge mapped back through the plane's affine map."""
    origin, m, start = plane
    inverse = np.linalg.pinv(m)
    normal = np.cross(m[:, 0], m[:, 1])
    normal /= np.linalg.norm(normal)
    curves = []
    for k in range(loop.TrimCount):
        trim = loop.Trims[k]
        if trim.EdgeIndex < 0:
            raise Skip("a trim without an edge on a plane")
        edge = curve_from(brep.Edges[trim.EdgeIndex].ToNurbsCurve(), "edge")
        if trim.IsReversed:
            edge = trim_loops.reverse_curve(edge)
        offset = edge.points - origin
        if np.abs(offset @ normal).max() > 1e-9 * size:
            raise Skip("an edge of a plane face off its plane")
        curves.append(BSplineCurve(edge.degree, edge.knots, start + offset @ inverse.T,
                                   edge.weights, f"trim{k}"))
    return curves


def _face(brep, index, name, meta):
    face = brep.Faces[index]
    nurbs = face.UnderlyingSurface().ToNurbsSurface()
    if nurbs is None:
        raise Skip("a face surface without a NURBS form")
    surface = surface_from(nurbs, f"{name}.face{index}")
    loops = []
    if not face.DuplicateFace(False).IsSurface:
        plane = affine_map(surface)
        if plane is None:
            raise Skip("a trimmed face on a surface other than a plane (rhino3dm 8.35 gives "
                        "no 2-D trim curves: mcneel/rhino3dm#701)")
        size = float(np.linalg.norm(np.ptp(surface.points.reshape(-1, 3), axis=0)))
        ordered = sorted((face.Loops[k] for k in range(len(face.Loops))),
                         key=lambda loop: str(loop.LoopType) != "BrepLoopType.Outer")
        loops = [_plane_loop(loop, brep, plane, size) for loop in ordered]
    orientation = "S_u x S_v is the face's normal as in the file"
    if face.OrientationIsReversed:
        surface = surface.swapped()
        loops = trim_loops.swap_uv(loops)
        orientation = ("the face is reversed in the file (OrientationIsReversed): u and v "
                       "swapped, so S_u x S_v is the face's normal")
    surface.meta.update(meta, orientation=orientation)
    return trimmed(surface, loops, trim_loops.prepare)


def _object_entities(rhino3dm, geometry, name, meta, skipped):
    """The engine entities of one model object's geometry."""
    if isinstance(geometry, rhino3dm.Extrusion):
        geometry = geometry.ToBrep(False)
    if isinstance(geometry, rhino3dm.Brep):
        made = []
        for k in range(len(geometry.Faces)):
            try:
                made.append(_face(geometry, k, name, dict(meta, source_face=k)))
            except Skip as why:
                skipped.add("Brep face", why)
        return made
    if isinstance(geometry, rhino3dm.Surface):
        nurbs = geometry.ToNurbsSurface()
        if nurbs is None:
            raise Skip("no NURBS form")
        surface = surface_from(nurbs, name)
        surface.meta.update(meta, orientation="S_u x S_v as in the file")
        return [surface]
    if isinstance(geometry, rhino3dm.Curve):
        nurbs = geometry.ToNurbsCurve()
        if nurbs is None:
            raise Skip("no NURBS form")
        curve = curve_from(nurbs, name)
        curve.meta.update(meta)
        return [curve]
    raise Skip("not geometry the engine reads")


def _with_trims(surface, surface_id, counts, trim_curves):
    """The surface with the loops written as TRIMS_NOTE says (taken out of trim_curves)."""
    try:
        counts = [int(n) for n in json.loads(counts)]
    except (ValueError, TypeError):
        raise Skip(f"its {TRIMS_KEY} user text {counts[:40]!r} is not a list of counts") from None
    keys = [[(surface_id, str(k), str(m)) for m in range(n)] for k, n in enumerate(counts)]
    missing = [" ".join(key[1:]) for loop in keys for key in loop if key not in trim_curves]
    if missing:
        raise Skip(f"trim curves (loop curve) {', '.join(missing[:3])} of its {len(counts)} "
                   f"loops are missing from the layer {TRIM_LAYER!r}")
    loops = [[trim_curves.pop(key) for key in loop] for loop in keys]
    return trimmed(surface, loops, trim_loops.prepare)


def units(rhino3dm: Any, model: Any) -> dict[str, str | float | None]:
    system = model.Settings.ModelUnitSystem
    name = getattr(system, "name", str(system).rsplit(".", 1)[-1])
    short, scale = UNITS.get(name, (name.lower(), None))
    return {"units": short, "unit_scale": scale,
            "model_tolerance": float(model.Settings.ModelAbsoluteTolerance)}


def read(
        path: str | os.PathLike, progress: Callable[[float], None] | None = None
) -> tuple[list[BSplineSurface | BSplineCurve], list[str]]:
    """(entities, report) of the .3dm file at `path`: BSplineSurfaces (Brep faces with their
    `trims`) and BSplineCurves with meta (source_format, source_entity, units, unit_scale,
    orientation); report lines name what was skipped and why. InputError for a file that is
    not .3dm, truncated or corrupted, before any entity is made."""
    import rhino3dm
    path = os.fspath(path)
    try:
        with open(path, "rb") as handle:
            header = handle.read(len(HEADER))
    except OSError as err:
        raise InputError(f"{path}: cannot read: {err.strerror or err}") from None
    if header != HEADER:
        raise InputError(f"{path}: not a Rhino .3dm file (it does not start with "
                         f"{HEADER.decode()!r})")
    model = rhino3dm.File3dm.Read(path)
    if model is None:
        raise InputError(f"{path}: a truncated or corrupted .3dm file: OpenNURBS (rhino3dm "
                         f"{rhino3dm.__version__}) cannot read it")
    meta = {"source_format": "3dm", **units(rhino3dm, model)}
    entities, skipped = [], Skipped()
    trim_curves, pending = {}, []  # our own trims (TRIMS_NOTE): curves by key, their surfaces
    objects = model.Objects
    count = len(objects)
    for index in range(count):
        item = objects[index]
        geometry = item.Geometry
        name = item.Attributes.Name or f"3dm.{index}"
        object_meta = dict(meta, source_entity=str(item.Attributes.Id))
        trim_of = item.Attributes.GetUserString(TRIM_OF_KEY)
        try:
            if trim_of and isinstance(geometry, rhino3dm.Curve):
                trim_curves[tuple(trim_of.split())] = curve_from(geometry.ToNurbsCurve(), name, 2)
                continue
            made = _object_entities(rhino3dm, geometry, name, object_meta, skipped)
            counts = item.Attributes.GetUserString(TRIMS_KEY)
            if counts and len(made) == 1 and isinstance(made[0], BSplineSurface):
                pending.append((len(entities), str(item.Attributes.Id), counts))
            entities += made
        except Skip as why:
            skipped.add(type(geometry).__name__, why)
        finally:
            if progress is not None:
                progress((index + 1) / count)
    for position, surface_id, counts in reversed(pending):
        try:
            entities[position] = _with_trims(entities[position], surface_id, counts, trim_curves)
        except Skip as why:
            skipped.add("NurbsSurface with trims", why)
            del entities[position]
    for _ in trim_curves:
        skipped.add("trim curve", f"its surface ({TRIM_OF_KEY}) is not in the file")
    return entities, skipped.report()


# ---------------------------------------------------------------------------------- writing

TRIM_LAYER = "offset_inspector trims (u, v)"  # the layer of the trim loops' 2-D curves
TRIMS_KEY = "offset_inspector.trims"  # a surface's user text: its loops' curve counts, "[4, 1]"
TRIM_OF_KEY = "offset_inspector.trim_of"  # a trim curve's: "<surface object id> <loop> <curve>"
META_KEY = "offset_inspector.meta"  # an object's user text: the entity's meta as JSON
TRIMS_NOTE = ("rhino3dm's Python API cannot build Brep trims (it has no ON_Brep::NewTrim / "
              "NewLoop, only Brep.CreateTrimmedPlane, which makes its own plane): a trimmed "
              "surface is written untrimmed, its loops as 2-D curves (u, v, 0) on the layer "
              f"{TRIM_LAYER!r}, each with the user text {TRIM_OF_KEY!r} = '<surface object id> "
              f"<loop> <curve>', the surface with {TRIMS_KEY!r} = its loops' curve counts")
UNIT_SYSTEMS = {short: name for name, (short, _) in UNITS.items()}


def _set_knots(knot_list, knots):
    """OpenNURBS keeps the knots without the two superfluous end knots (n + order - 2)."""
    for i, value in enumerate(knots[1:-1]):
        knot_list[i] = float(value)


def _homogeneous(points, weights):
    """(w x, w y, w z, w) of Euclidean points (z = 0 for 2-D ones): OpenNURBS's control points."""
    w = np.ones(points.shape[:-1]) if weights is None else weights
    xyz = np.zeros(points.shape[:-1] + (3,))
    xyz[..., :points.shape[-1]] = points
    return np.concatenate([xyz * w[..., None], w[..., None]], axis=-1)


def nurbs_curve(rhino3dm: Any, curve: BSplineCurve) -> Any:
    """The curve as an ON_NurbsCurve (2-D points get z = 0)."""
    nurbs = rhino3dm.NurbsCurve(3, curve.weights is not None, curve.degree + 1,
                                len(curve.points))
    _set_knots(nurbs.Knots, curve.knots)
    for i, (x, y, z, w) in enumerate(_homogeneous(curve.points, curve.weights).tolist()):
        nurbs.Points[i] = rhino3dm.Point4d(x, y, z, w)
    return nurbs


def nurbs_surface(rhino3dm: Any, surface: BSplineSurface) -> Any:
    """The surface as an ON_NurbsSurface."""
    (nu, nv), (p, q) = surface.shape, surface.degree
    nurbs = rhino3dm.NurbsSurface.Create(3, surface.weights is not None, p + 1, q + 1, nu, nv)
    _set_knots(nurbs.KnotsU, surface.knots[0])
    _set_knots(nurbs.KnotsV, surface.knots[1])
    homogeneous = _homogeneous(surface.points, surface.weights).tolist()
    for i in range(nu):
        for j in range(nv):
            nurbs.Points[i, j] = rhino3dm.Point4d(*homogeneous[i][j])
    return nurbs


def _attributes(rhino3dm, entity, layer=None):
    attributes = rhino3dm.ObjectAttributes()
    attributes.Name = str(entity.name)
    if layer is not None:
        attributes.LayerIndex = layer
    meta = json.dumps(entity.meta, default=lambda v: np.asarray(v).tolist())
    attributes.SetUserString(META_KEY, meta)
    return attributes


not_written = spline_problem  # why .3dm does not take an entity (cad.write asks)


def write(path: str | os.PathLike,
          entities: Sequence[BSplineSurface | BSplineCurve], units: str | None,
          progress: Callable[[float], None] | None = None) -> list[str]:
    """A .3dm file (OpenNURBS archive version 8) of BSplineSurfaces (NurbsSurface objects; a
    trimmed one with its loops as 2-D curves on TRIM_LAYER: TRIMS_NOTE, recorded in the file's
    user text) and BSplineCurves (NurbsCurve objects; 2-D ones at z = 0); `units` an engine
    unit name (UNITS) or None (no unit system). Written whole or not at all; returns its notes
    (the trims' layer, when there are trims). `progress(fraction)` as the entities are added."""
    import rhino3dm
    from .exchange import atomic_path
    if units is not None and units not in UNIT_SYSTEMS:
        raise InputError(f"Rhino .3dm has no unit {units!r} (its units: "
                         f"{', '.join(UNIT_SYSTEMS)})")
    model = rhino3dm.File3dm()
    system = UNIT_SYSTEMS[units] if units is not None else "None"
    model.Settings.ModelUnitSystem = getattr(rhino3dm.UnitSystem, system)
    trim_layer = None
    for index, entity in enumerate(entities):
        if progress is not None:
            progress(index / len(entities))
        if isinstance(entity, BSplineCurve):
            model.Objects.AddCurve(nurbs_curve(rhino3dm, entity),
                                   _attributes(rhino3dm, entity))
            continue
        loops = getattr(entity, "trims", None) or []
        attributes = _attributes(rhino3dm, entity)
        if loops:
            attributes.SetUserString(TRIMS_KEY, json.dumps([len(loop) for loop in loops]))
        surface_id = model.Objects.AddSurface(nurbs_surface(rhino3dm, entity), attributes)
        if loops and trim_layer is None:
            trim_layer = model.Layers.AddLayer(TRIM_LAYER, (255, 128, 0, 255))
            model.Strings[TRIMS_KEY] = TRIMS_NOTE
        for k, loop in enumerate(loops):
            for m, curve in enumerate(loop):
                trim = _attributes(rhino3dm, curve, trim_layer)
                trim.SetUserString(TRIM_OF_KEY, f"{surface_id} {k} {m}")
                trim.Name = f"{entity.name}.trim{k}.{m}"
                model.Objects.AddCurve(nurbs_curve(rhino3dm, curve), trim)
    with atomic_path(path) as temporary:
        if not model.Write(temporary, 8):
            raise InputError(f"{os.fspath(path)}: OpenNURBS (rhino3dm "
                             f"{rhino3dm.__version__}) could not write the file")
    trimmed_count = sum(1 for e in entities if getattr(e, "trims", None))
    return [f"{trimmed_count} trimmed surfaces written untrimmed, their trim loops as 2-D "
            f"curves on the layer {TRIM_LAYER!r} (rhino3dm cannot build Brep trims)"
            ] if trimmed_count else []
