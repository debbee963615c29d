"""IGES 5.3 files (US PRO/IPO-100) into engine entities, through pyiges for the file's records.

pyiges (imported when `read` runs) splits the Directory Entry and Parameter Data sections
(IGES 5.3 Sec. 2.2.4-2.2.5) into entities; this module maps the geometry to the engine:
entity 128 (rational B-spline surface, Sec. 4.24) -> BSplineSurface, 126 (rational B-spline
curve, Sec. 4.23) -> BSplineCurve, 110 (line, Sec. 4.13) and 100 (circular arc, Sec. 4.3, as
exact rational quadratic arcs) -> BSplineCurve, 102 (composite curve, Sec. 4.4) -> its pieces,
124 (transformation matrix, Sec. 4.21) applied to the entities pointing to it (composed through
the 124s it points to), 144 (trimmed surface, Sec. 4.34) with its 142 curves on a surface
(Sec. 4.32): the parameter-space curves B of the outer boundary and of the holes become the
surface's `trims` (formats.trims), oriented outer counter-clockwise, holes clockwise; 143
(bounded surface, Sec. 4.33) the same way from its 141 boundaries' (Sec. 4.31)
parameter-space curves, each curve's sense flag applied, the loop of the largest area the
outer one (a boundary of model-space curves only: mapped exactly on a plane or a flat 128
parallelogram, else the surface on its natural bounds, counted in the report); 120
(surface of revolution, Sec. 4.18) -> the exact rational revolution of its generatrix
(splines.revolution), its 144's curves mapped from (t, theta) into its parameters (iso-lines
exactly, others fitted and flagged: trims.mapped_loops); 122 (tabulated cylinder, Sec. 4.19)
-> the exact sweep of its directrix, its 144's u scaled from [0, 1] onto the directrix's
parameter; a 144 on a 108 (plane, Sec. 4.12) -> the patch bounding its loops, its 142s'
model-space curves mapped exactly into the plane's axes. Units
come from the Global section (Sec. 2.2.4.3: parameters 13-15, model scale, unit flag and name).
Before any entity is made, the file's sections are checked (every line 80 columns wide with
its section letter, the Terminate record's counts equal to the sections' lengths), and counts
of knots, weights and control points are checked against each entity's degree and upper index
(pyiges slices them without checking). Entities of their own (independent, or logically
dependent: a group's members) of other kinds are skipped and counted in the report (one line
per kind and reason), never dropped silently.
"""
from __future__ import annotations

import collections
import contextlib
import datetime
import io
import itertools
import os
import re
from collections.abc import Callable, Sequence

import numpy as np

from ..splines.bspline import BSplineCurve, BSplineSurface, default_tolerance
from ..splines.revolution import SWEEP_SLACK, arc, plane_patch, revolve
from ..errors import InputError
from . import trims as trim_loops
from .cad import real, spline_problem
from .skips import Skip, Skipped, trimmed
from ..splines.types import Rectangle

# Global section unit flags (IGES 5.3 Sec. 2.2.4.3.14): flag -> (name, metres per unit)
UNITS = {1: ("in", 0.0254), 2: ("mm", 0.001), 4: ("ft", 0.3048), 5: ("mi", 1609.344),
         6: ("m", 1.0), 7: ("km", 1000.0), 8: ("mil", 2.54e-5), 9: ("um", 1e-6),
         10: ("cm", 0.01), 11: ("uin", 2.54e-8)}
UNIT_NAMES = {"IN": 1, "INCH": 1, "MM": 2, "FT": 4, "MI": 5, "M": 6, "KM": 7, "MIL": 8,
              "UM": 9, "MICRON": 9, "CM": 10, "UIN": 11}
ENTITY_NAMES = {100: "circular arc", 102: "composite curve", 104: "conic arc", 106: "copious data",
                108: "plane", 110: "line", 112: "parametric spline curve",
                114: "parametric spline surface", 116: "point", 118: "ruled surface",
                120: "surface of revolution", 122: "tabulated cylinder",
                124: "transformation matrix", 126: "rational B-spline curve",
                128: "rational B-spline surface", 130: "offset curve", 140: "offset surface",
                141: "boundary", 142: "curve on a parametric surface", 143: "bounded surface",
                144: "trimmed surface", 186: "manifold solid B-rep object", 190: "plane surface",
                192: "right circular cylindrical surface", 196: "spherical surface",
                198: "toroidal surface", 314: "color definition", 402: "associativity instance",
                406: "property", 408: "singular subfigure instance", 502: "vertex list",
                504: "edge list", 508: "loop", 510: "face", 514: "shell"}
CURVES = (100, 102, 110, 126)


def _name(kind):
    return f"entity {kind} ({ENTITY_NAMES.get(kind, 'unknown kind')})"


def _check_sections(path, text):
    """The fixed-format file's sections (IGES 5.3 Sec. 2.1-2.2): InputError naming the file and
    the first problem. Returns the Global section's text (columns 1-72 of its lines)."""
    lines = text.splitlines()
    if not lines:
        raise InputError(f"{path}: an empty file, not IGES")
    letters = [line[72:73] for line in lines]
    counts = collections.Counter(letters)
    bad = next((i for i, c in enumerate(letters) if c not in "SGDPT" or not c), None)
    if bad is not None or counts["D"] == 0 or counts["S"] == 0:
        where = f"line {bad + 1} has no section letter S, G, D, P or T in column 73" \
            if bad is not None else "it has no Start or Directory Entry section"
        raise InputError(f"{path}: not an IGES file (fixed 80-column format): {where}")
    order = "".join(c for c, _ in itertools.groupby(letters))
    if order not in ("SGDPT", "SGDP"):
        raise InputError(f"{path}: its sections come in the order {order}, IGES needs S G D P T")
    if order == "SGDP":
        raise InputError(f"{path}: the file is truncated: it has no Terminate (T) record "
                         f"({len(lines)} lines read)")
    terminate = lines[-1]
    expected = {}
    for letter, start in zip("SGDP", range(0, 32, 8)):
        field = terminate[start:start + 8]
        if field[:1] != letter or not field[1:].strip().isdigit():
            raise InputError(f"{path}: the Terminate record {terminate[:32]!r} is corrupted")
        expected[letter] = int(field[1:])
    for letter, number in expected.items():
        if counts[letter] != number:
            raise InputError(f"{path}: the file is truncated or corrupted: its Terminate record "
                             f"counts {number} {letter} lines, the file holds {counts[letter]}")
    if counts["D"] % 2:
        raise InputError(f"{path}: the Directory Entry section has an odd number of lines")
    return "".join(line[:72] for line, c in zip(lines, letters) if c == "G")


def _global_fields(text, separators):
    """The Global section's parameters as strings (Hollerith strings nH... decoded)."""
    delimiter, record = separators
    fields, i = [], 0
    while i < len(text):
        match = re.match(r"\s*(\d+)H", text[i:])
        if match:
            start = i + match.end()
            count = int(match.group(1))
            fields.append(text[start:start + count])
            i = start + count
            while i < len(text) and text[i] not in (delimiter, record):
                i += 1
        else:
            ends = [k for k in (text.find(delimiter, i), text.find(record, i)) if k >= 0]
            k = min(ends) if ends else len(text)
            fields.append(text[i:k].strip())
            i = k
        if i >= len(text) or text[i] == record:
            break
        i += 1
    return fields


def units(path: str, global_text: str) -> dict[str, str | float | None]:
    """{units, unit_scale (metres per unit), model_scale} of the Global section."""
    from pyiges import Iges
    try:
        separators = Iges._parse_separators_from_first_global_line(global_text)
    except (RuntimeError, IndexError):
        raise InputError(f"{path}: the Global section is corrupted (no parameter or record "
                         "delimiter)") from None
    fields = _global_fields(global_text, separators)
    if len(fields) < 15:
        raise InputError(f"{path}: the Global section holds {len(fields)} parameters, at least "
                         "15 are needed (unit flag and name)")
    try:
        flag = int(fields[13] or 1)
        model_scale = float((fields[12] or "1").replace("D", "E"))
    except ValueError:
        raise InputError(f"{path}: the Global section's unit flag {fields[13]!r} or model scale "
                         f"{fields[12]!r} is not a number") from None
    if flag == 3:
        flag = UNIT_NAMES.get(fields[14].strip().upper().lstrip("."), 3)
    if flag not in UNITS:
        raise InputError(f"{path}: the Global section's unit flag {fields[13]} (name "
                         f"{fields[14]!r}) is not one IGES 5.3 defines")
    name, scale = UNITS[flag]
    return {"units": name, "unit_scale": scale, "model_scale": model_scale}


def _check_count(p, need, at, what):
    """The parameter count: exactly `need`, or `need` then the optional pointer groups (IGES
    5.3 Sec. 2.2.4.5.2: a count of associativity pointers, then one of property pointers)."""
    extra = p.size - need
    if extra == 0:
        return
    if extra >= 2:
        associations = int(p[need]) if p[need] == int(p[need]) >= 0 else -1
        if associations >= 0 and need + associations + 1 < p.size:
            properties = p[need + associations + 1]
            if properties == int(properties) >= 0 and \
                    p.size == need + associations + 2 + int(properties):
                return
    raise InputError(f"{at}: {what} need {need} parameters ({'knots, weights, points, ranges'}, "
                     f"then optional pointer groups), it has {p.size}")


def _numbers(e, path):
    """The raw parameters of a pyiges entity as floats (a corrupted one: InputError)."""
    raw = e.parameters[0][1:]
    try:
        return np.array(list(map(float, raw)))
    except ValueError:  # the slow way: Fortran exponents (1.5D3), empty (default) fields
        pass
    try:
        return np.array([float(t.replace("D", "E").replace("d", "e")) if t.strip() else 0.0
                         for t in raw])
    except ValueError:
        raise InputError(f"{path}: the parameters of {_name(e.d['entity_type_number'])} at "
                         f"directory line {e.sequence_number} are not numbers") from None


class _Reader:
    def __init__(self, path, doc, meta):
        self.path, self.doc, self.meta = path, doc, meta
        self.matrices = {}

    def entity(self, pointer, by):
        try:
            return self.doc[int(pointer)]
        except (KeyError, ValueError, TypeError):
            raise InputError(f"{self.path}: {_name(by.d['entity_type_number'])} at directory "
                             f"line {by.sequence_number} points to {pointer}, which is no "
                             "directory entry") from None

    def matrix(self, e, depth=0):
        """(R, t) of the entity's transformation (composed), or None."""
        pointer = e.d.get("transform")
        if not pointer:
            return None
        if pointer in self.matrices:
            return self.matrices[pointer]
        t = self.entity(pointer, e)
        if t.d["entity_type_number"] != 124 or depth > 32:
            raise InputError(f"{self.path}: the transformation of the entity at directory line "
                             f"{e.sequence_number} is not a chain of entities 124")
        p = _numbers(t, self.path)
        if p.size < 12:
            raise InputError(f"{self.path}: entity 124 at directory line {t.sequence_number} "
                             f"has {p.size} parameters, 12 are needed")
        m = p[:12].reshape(3, 4)
        r, v = m[:, :3], m[:, 3]
        outer = self.matrix(t, depth + 1)
        if outer is not None:
            r, v = outer[0] @ r, outer[0] @ v + outer[1]
        self.matrices[pointer] = (r, v)
        return r, v

    def transformed(self, points, e):
        m = self.matrix(e)
        return points if m is None else points @ m[0].T + m[1]

    def label(self, e):
        return f"iges.D{e.sequence_number}"

    # ------------------------------------------------------------------ curves

    def curves(self, e):
        """The entity (a curve) as a list of 3-D BSplineCurves, transformed."""
        kind = e.d["entity_type_number"]
        if kind == 102:
            p = _numbers(e, self.path)
            count = int(p[0]) if p.size else 0
            if count < 1 or p.size < count + 1:
                raise InputError(f"{self.path}: entity 102 at directory line {e.sequence_number}"
                                 f" lists {p.size - 1} of its {count} curves")
            return [self._moved(c, e) for ptr in p[1:count + 1]
                    for c in self.curves(self.entity(int(ptr), e))]
        if kind == 126:
            curve = self._bspline_curve(e)
        elif kind == 110:
            p = _numbers(e, self.path)
            if p.size < 6:
                raise InputError(f"{self.path}: entity 110 at directory line {e.sequence_number}"
                                 " has fewer than 6 coordinates")
            curve = BSplineCurve(1, [0, 0, 1, 1], p[:6].reshape(2, 3), name=self.label(e))
        elif kind == 100:
            curve = self._arc(e)
        else:
            raise Skip(f"a curve of {_name(kind)}, not read")
        return [self._moved(curve, e)]

    def _moved(self, curve, e):
        if self.matrix(e) is None:
            return curve
        return BSplineCurve(curve.degree, curve.knots, self.transformed(curve.points, e),
                            curve.weights, curve.name)

    def _bspline_curve(self, e):
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 126 at directory line {e.sequence_number}"
        if p.size < 6:
            raise InputError(f"{at} has {p.size} parameters")
        k, m = int(p[0]), int(p[1])
        if m < 1 or k < m:
            raise InputError(f"{at}: degree {m} and upper index {k}: a curve needs "
                             "1 <= degree <= upper index")
        n_knots, n = k + m + 2, k + 1
        need = 6 + n_knots + n + 3 * n + 2
        planar = p.size >= need + 3 and int(p[2]) == 1  # a planar curve: its unit normal
        try:
            _check_count(p, need + 3 * planar, at, f"degree {m} and {n} control points")
        except InputError:
            if planar or p.size != need + 3:
                raise
            # a normal written for a curve not flagged planar (OpenCASCADE writes one always)
        knots = p[6:6 + n_knots]
        weights = p[6 + n_knots:6 + n_knots + n]
        points = p[6 + n_knots + n:6 + n_knots + 4 * n].reshape(n, 3)
        v0, v1 = p[6 + n_knots + 4 * n:6 + n_knots + 4 * n + 2]
        polynomial = int(p[4]) == 1
        curve = BSplineCurve(m, knots, points, None if polynomial else weights, self.label(e))
        lo, hi = curve.domain
        if max(abs(v0 - lo), abs(v1 - hi)) > 1e-12 * (hi - lo):
            raise Skip(f"a parameter range [{v0:g}, {v1:g}] inside its knots' domain "
                        f"[{lo:g}, {hi:g}], not read yet")
        return curve

    def _arc(self, e):
        """A circular arc in the plane z = ZT (counter-clockwise from its start to its end) as
        exact rational quadratic pieces of at most 90 degrees (splines.revolution.arc)."""
        p = _numbers(e, self.path)
        if p.size < 7:
            raise InputError(f"{self.path}: entity 100 at directory line {e.sequence_number} "
                             "has fewer than 7 parameters")
        zt, center, start = p[0], p[1:3], p[3:5]
        a0, sweep = self._arc_angles(e)
        return arc((*center, zt), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                   float(np.linalg.norm(start - center)), a0, sweep, self.label(e))

    def _arc_angles(self, e):
        """(start angle, sweep) of an entity 100, its parameter range (IGES 5.3 Sec. 4.3: the
        arc is parameterised by its angle)."""
        p = _numbers(e, self.path)
        center, start, end = p[1:3], p[3:5], p[5:7]
        a0 = float(np.arctan2(*(start - center)[::-1]))
        sweep = float((np.arctan2(*(end - center)[::-1]) - a0) % (2 * np.pi))
        return a0, (sweep if sweep >= 1e-14 else 2 * np.pi)  # start = end: a full circle

    # ---------------------------------------------------------------- surfaces

    def surface(self, e):
        """Entity 128 as a BSplineSurface, or 120 (`revolution`), 122 (`tabulated_cylinder`)."""
        return self.parameterised_surface(e)[0]

    def parameterised_surface(self, e):
        """(surface, AngleMaps, scale) from the file's (u, v) onto the surface's parameters:
        scale None or the ((offset, factor) per parameter) taking the file's first, then the
        maps; a 128 keeps its own, a 120's angles map onto its rational arcs (`revolution`), a
        122's u is scaled (`tabulated_cylinder`)."""
        kind = e.d["entity_type_number"]
        if kind == 120:
            return self.revolution(e)
        if kind == 122:
            return self.tabulated_cylinder(e)
        if kind != 128:
            raise Skip(f"a surface of {_name(kind)}, not read yet")
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 128 at directory line {e.sequence_number}"
        if p.size < 9:
            raise InputError(f"{at} has {p.size} parameters")
        k1, k2, m1, m2 = (int(x) for x in p[:4])
        if min(m1, m2) < 1 or k1 < m1 or k2 < m2:
            raise InputError(f"{at}: degrees ({m1}, {m2}) and upper indices ({k1}, {k2}): a "
                             "surface needs 1 <= degree <= upper index in each direction")
        n1, n2 = k1 + 1, k2 + 1
        a, b = k1 + m1 + 2, k2 + m2 + 2
        need = 9 + a + b + 4 * n1 * n2 + 4
        _check_count(p, need, at, f"degrees ({m1}, {m2}) and {n1} x {n2} control points")
        ku, kv = p[9:9 + a], p[9 + a:9 + a + b]
        w = p[9 + a + b:9 + a + b + n1 * n2]
        points = p[9 + a + b + n1 * n2:9 + a + b + 4 * n1 * n2]
        u0, u1, v0, v1 = p[9 + a + b + 4 * n1 * n2:need]
        # IGES runs the first index fastest: W(0,0), W(1,0), ... (i along u)
        points = points.reshape(n2, n1, 3).transpose(1, 0, 2)
        weights = w.reshape(n2, n1).T
        polynomial = int(p[6]) == 1
        surface = BSplineSurface((m1, m2), (ku, kv), self.transformed(points, e),
                                 None if polynomial else weights, self.label(e))
        (a0, a1), (b0, b1) = surface.domain
        size = max(a1 - a0, b1 - b0)
        if max(abs(u0 - a0), abs(u1 - a1), abs(v0 - b0), abs(v1 - b1)) > 1e-12 * size:
            raise Skip("a parameter range inside its knots' domain, not read yet")
        return surface, (None, None), None

    def tabulated_cylinder(self, e):
        """Entity 122 (tabulated cylinder, Sec. 4.19): the directrix C (a 110, 100 or 126) swept
        along L - C(t0), L the generatrix's terminate point: S(u, v) = C(t) + v (L - C(t0)),
        exactly (C's control points and the same moved: degree (C's, 1)). The file's u runs
        over [0, 1] across C's range (t = t0 + u (t1 - t0)), v over [0, 1]; the surface's u is
        C's own parameter (an arc's: through its angle map), so its loops are scaled first
        (exact)."""
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 122 at directory line {e.sequence_number}"
        if p.size < 4:
            raise InputError(f"{at} has {p.size} parameters, 4 are needed")
        directrix_entity = self.entity(int(p[0]), e)
        pieces = self.curves(directrix_entity)
        if len(pieces) != 1:
            raise Skip(f"a tabulated cylinder of a composite directrix ({len(pieces)} curves), "
                       "not read yet")
        (directrix,) = pieces
        (t0, t1) = directrix.domain
        sweep = p[1:4] - directrix.evaluate([t0])[0]
        points = np.stack([directrix.points, directrix.points + sweep], axis=1)
        weights = None if directrix.weights is None else np.stack([directrix.weights] * 2, 1)
        points = self.transformed(points.reshape(-1, 3), e).reshape(points.shape)
        surface = BSplineSurface((directrix.degree, 1), (directrix.knots, [0, 0, 1, 1]),
                                 points, weights, self.label(e))
        along = self._arc_angles(directrix_entity) \
            if directrix_entity.d["entity_type_number"] == 100 else None
        return surface, (along, None), ((t0, t1 - t0), (0.0, 1.0))  # file (u, v) -> (t, v)

    def revolution(self, e):
        """Entity 120 (surface of revolution, Sec. 4.18): the generatrix C (a 110, 100 or 126)
        turned about the axis L (a 110, from its start to its end, right-handed) from the start
        angle SA to the terminate angle TA, exactly (splines.revolution.revolve, NURBS Book
        A8.1). The file's parameters are (t, theta): C's own t first, the angle second; the
        surface's are (u, v) = (the arc's parameter, t), so the map is the swap and the angle
        map (and a 100 generatrix's angle map in t)."""
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 120 at directory line {e.sequence_number}"
        if p.size < 4:
            raise InputError(f"{at} has {p.size} parameters, 4 are needed")
        axis_entity, generatrix_entity = (self.entity(int(x), e) for x in p[:2])
        if axis_entity.d["entity_type_number"] != 110:
            raise InputError(f"{at}: its axis is {_name(axis_entity.d['entity_type_number'])}, "
                             "not a line (110)")
        (axis,) = self.curves(axis_entity)
        pieces = self.curves(generatrix_entity)
        if len(pieces) != 1:
            raise Skip(f"a surface of revolution of a composite generatrix ({len(pieces)} "
                       "curves), not read yet")
        start, terminate = float(p[2]), float(p[3])
        if not 0 < terminate - start <= 2 * np.pi * (1 + SWEEP_SLACK):
            raise InputError(f"{at}: its angles [{start:g}, {terminate:g}] are not an increasing "
                             "range of at most a full turn")
        surface = revolve(pieces[0], axis.points[0], axis.points[1] - axis.points[0],
                          terminate - start, start, self.label(e))
        points = self.transformed(surface.points.reshape(-1, 3), e).reshape(surface.shape + (3,))
        surface = BSplineSurface(surface.degree, surface.knots, points, surface.weights,
                                 surface.name)
        along = self._arc_angles(generatrix_entity) \
            if generatrix_entity.d["entity_type_number"] == 100 else None
        return surface, ((start, terminate - start), along), None

    def trimmed(self, e):
        """Entity 144 (Sec. 4.34): the surface with its loops (outer first: the 144 names its
        outer boundary, or none for the natural one), transformed by the 144's own
        transformation too (`face`)."""
        p = _numbers(e, self.path)
        if p.size < 4:
            raise InputError(f"{self.path}: entity 144 at directory line {e.sequence_number} "
                             f"has {p.size} parameters, at least 4 are needed")
        surface_pointer, has_outer, holes, outer = (int(x) for x in p[:4])
        if p.size < 4 + holes:
            raise InputError(f"{self.path}: entity 144 at directory line {e.sequence_number} "
                             f"lists {p.size - 4} of its {holes} holes")
        base_entity = self.entity(surface_pointer, e)
        boundaries = [self.entity(int(ref), e) for ref in [outer] * bool(has_outer) + list(
            p[4:4 + holes])]
        if base_entity.d["entity_type_number"] == 108:
            if not has_outer:
                raise Skip("a trimmed plane without an outer boundary (a 108 is unbounded)")
            return self.trimmed_plane(e, base_entity, [self.model_loop(b) for b in boundaries])
        loops = [self.loop(b) for b in boundaries]
        if holes and not has_outer:
            loops.insert(0, None)  # the natural boundary, made once the surface is
        return self.face(e, base_entity, loops)

    def bounded(self, e):
        """Entity 143 (bounded surface, Sec. 4.33: TYPE, the surface SPTR, N, N pointers to
        141 boundaries) like a 144: each 141 (Sec. 4.31) a loop, from its parameter-space
        curves (`boundary_loop_of`), on a plane (108) from its model-space curves mapped
        exactly into the plane's axes (`trimmed_plane`). A 143 does not say which boundary is
        the outer one: the loop enclosing the largest area is (trims.outer_first). Where a 141
        gives no parameter-space curves (TYPE 0), its model-space curves are taken into (u, v)
        where an exact route exists: on a plane, and on a flat 128 parallelogram
        (`affine_loops`); on other surfaces none does (a projection onto a NURBS surface is an
        iteration): the surface is read on its natural bounds and meta `trims_not_read` says
        why (counted in the report)."""
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 143 at directory line {e.sequence_number}"
        if p.size < 3:
            raise InputError(f"{at} has {p.size} parameters, at least 3 are needed")
        kind, surface_pointer, count = (int(x) for x in p[:3])
        if kind not in (0, 1) or count < 1 or p.size < 3 + count:
            raise InputError(f"{at}: its type {kind} (0 or 1) or its {count} boundaries (listed: "
                             f"{p.size - 3}) are not a bounded surface's")
        base_entity = self.entity(surface_pointer, e)
        boundaries = [self.boundary(self.entity(int(ref), e), surface_pointer)
                      for ref in p[3:3 + count]]
        if base_entity.d["entity_type_number"] == 108:
            return self.trimmed_plane(e, base_entity, [b[0] for b in boundaries],
                                      outer_known=False)
        if kind == 0 or any(b[1] is None for b in boundaries):
            loops = None
            if base_entity.d["entity_type_number"] == 128:
                loops = affine_loops(self.surface(base_entity), [b[0] for b in boundaries])
            if loops is not None:
                return self.face(e, base_entity, trim_loops.outer_first(loops))
            surface = self.face(e, base_entity, [])
            surface.meta["trims_not_read"] = (
                "boundaries (141) with model-space curves only: no exact route onto the "
                "surface's (u, v), read on its natural bounds")
            return surface
        return self.face(e, base_entity, trim_loops.outer_first([b[1] for b in boundaries]))

    def boundary(self, e, surface_pointer):
        """Entity 141 (boundary, Sec. 4.31: TYPE, PREF, SPTR, N, then per curve its model-space
        curve CRVPT, its sense SENSE (1 as it runs, 2 reversed), K and K parameter-space
        curves): (model-space loop, parameter-space loop or None), each the curves in the
        boundary's order, reversed where SENSE is 2 (the model curve and its parameter-space
        curves together). The parameter-space curves are read whatever PREF prefers when
        there are some: they are the trims' own form; None where TYPE is 0 or a curve has
        none."""
        if e.d["entity_type_number"] != 141:
            raise Skip(f"a boundary of {_name(e.d['entity_type_number'])}, not read")
        p = _numbers(e, self.path)
        at = f"{self.path}: entity 141 at directory line {e.sequence_number}"
        if p.size < 4:
            raise InputError(f"{at} has {p.size} parameters, at least 4 are needed")
        kind, surface = int(p[0]), int(p[2])
        if surface != surface_pointer:
            raise Skip(f"a boundary on another surface (D{surface}) than its bounded surface's")
        model, parameter, i = [], [], 4
        for _ in range(int(p[3])):
            if p.size < i + 3 or p.size < i + 3 + int(p[i + 2]):
                raise InputError(f"{at}: its {int(p[3])} curves are not all listed")
            curve, sense, k = int(p[i]), int(p[i + 1]), int(p[i + 2])
            if sense not in (1, 2):
                raise InputError(f"{at}: a curve's sense flag is {sense}, not 1 or 2")
            ordered = trim_loops.reverse_loop if sense == 2 else list
            model += ordered(self.curves(self.entity(curve, e)))
            if kind == 1 and k and parameter is not None:
                parameter += ordered([c for ref in p[i + 3:i + 3 + k]
                                      for c in self.parameter_curves(self.entity(int(ref), e))])
            else:
                parameter = None
            i += 3 + k
        return model, parameter

    def face(self, e, base_entity, loops):
        """The surface of `base_entity` (128, 120, 122), moved by the trimmed entity e's own
        transformation, with its loops (outer first; None: the domain's boundary) taken from
        the file's (u, v) into the surface's parameters (a 120's swapped and its angles
        mapped, a 122's u scaled: `parameterised_surface`)."""
        base, maps, scale = self.parameterised_surface(base_entity)
        revolved = base_entity.d["entity_type_number"] == 120
        points = self.transformed(base.points.reshape(-1, 3), e).reshape(base.points.shape)
        surface = BSplineSurface(base.degree, base.knots, points, base.weights, self.label(e))
        natural = [k for k, loop in enumerate(loops) if loop is None]
        loops = [loop for loop in loops if loop is not None]
        if (revolved or scale) and loops:
            if revolved:  # the 120's (t, theta) onto (u, v): swapped
                loops = [[trim_loops.swap_uv_curve(c) for c in loop] for loop in loops]
            else:  # the 122's u over [0, 1] onto its directrix's own parameter
                offset, factor = np.array(scale).T
                loops = [[BSplineCurve(c.degree, c.knots, offset + factor * c.points,
                                       c.weights, c.name) for c in loop] for loop in loops]
            loops = trim_loops.turned_into_ranges(loops, maps)
            try:
                loops, fitted = trim_loops.mapped_loops(loops, maps, surface)
            except InputError as err:
                raise Skip(str(err).split(": ", 1)[1]) from None
            if fitted:
                surface.meta["trims_fitted"] = (
                    f"{fitted} trimming curves fitted into the surface's parameters within "
                    f"{trim_loops.FIT_TOLERANCE:g} of its size (not iso-lines of its angles)")
        if natural:
            loops.insert(0, boundary_loop(base.domain))
        return trimmed(surface, loops, trim_loops.prepare)

    def trimmed_plane(self, e, plane, model_loops, outer_known=True):
        """A 144 or 143 on a plane (entity 108, Sec. 4.12: A x + B y + C z = D, no parameters
        of its own): the bilinear patch (splines.revolution.plane_patch) of the rectangle
        bounding its loops in the plane's axes (origin the foot of the origin, x across the
        normal (A, B, C) from the coordinate axis least along it, y = n x x: S_u x S_v along
        (A, B, C)), the loops the model-space curves C (`model_loops`, 3-D) mapped into those
        axes (an affine map: exact), the outer one first (else found: trims.outer_first); on
        the rectangle's boundary alone: untrimmed."""
        p = _numbers(plane, self.path)
        if p.size < 4 or not np.linalg.norm(p[:3]) > 0:
            raise InputError(f"{self.path}: entity 108 at directory line {plane.sequence_number}"
                             " has no normal (A, B, C)")
        normal = p[:3] / np.linalg.norm(p[:3])
        origin = p[3] * p[:3] / np.dot(p[:3], p[:3])
        x = np.cross(normal, np.eye(3)[int(np.argmin(np.abs(normal)))])
        x /= np.linalg.norm(x)
        y = np.cross(normal, x)
        axes = np.stack([x, y], axis=1)
        loops = [[BSplineCurve(c.degree, c.knots, (c.points - origin) @ axes, c.weights,
                               c.name) for c in loop] for loop in model_loops]
        if not outer_known:
            loops = trim_loops.outer_first(loops)
        points = np.concatenate([c.points for loop in loops for c in loop])
        box = tuple(zip(points.min(axis=0).tolist(), points.max(axis=0).tolist()))
        patch = plane_patch(origin, x, y, *box, self.label(e))
        patch = BSplineSurface(patch.degree, patch.knots, self.transformed(
            patch.points.reshape(-1, 3), plane).reshape(patch.points.shape), None, patch.name)
        surface = BSplineSurface(patch.degree, patch.knots, self.transformed(
            patch.points.reshape(-1, 3), e).reshape(patch.points.shape), None, self.label(e))
        if trim_loops.is_box_boundary(loops, box):
            return surface
        return trimmed(surface, loops, trim_loops.prepare)

    def model_loop(self, e):
        """Entity 142: its model-space curve C (3-D curves, transformed)."""
        if e.d["entity_type_number"] != 142:
            raise Skip(f"a boundary of {_name(e.d['entity_type_number'])}, not read")
        p = _numbers(e, self.path)
        if p.size < 4 or not int(p[3]):
            raise Skip("a plane's boundary without a model-space curve")
        return self.curves(self.entity(int(p[3]), e))

    def loop(self, e):
        """Entity 142: its parameter-space curve B as 2-D curves."""
        if e.d["entity_type_number"] != 142:
            raise Skip(f"a boundary of {_name(e.d['entity_type_number'])}, not read")
        p = _numbers(e, self.path)
        if p.size < 4:
            raise InputError(f"{self.path}: entity 142 at directory line {e.sequence_number} "
                             f"has {p.size} parameters, 5 are needed")
        b_pointer = int(p[2])
        if not b_pointer:
            raise Skip("a boundary with only a model-space curve (no parameter-space one), "
                        "not read yet")
        return self.parameter_curves(self.entity(b_pointer, e))

    def parameter_curves(self, e):
        """A parameter-space curve (a 126, 110, 100 or 102 in the plane z = 0 of (u, v)) as
        2-D curves."""
        return [BSplineCurve(c.degree, c.knots, c.points[:, :2], c.weights, c.name)
                for c in self.curves(e)]


def affine_loops(surface: BSplineSurface, model_loops: list[list[BSplineCurve]]
                 ) -> list[list[BSplineCurve]] | None:
    """Model-space loops in the (u, v) of a flat bilinear patch (degree (1, 1), 2 x 2 control
    points, equal weights, a parallelogram: S = P00 + s (P10 - P00) + t (P01 - P00), s and t
    the parameters scaled onto [0, 1], an affine map), through its inverse on the control
    points: exact, rational curves too (an affine map commutes with the rational combination,
    NURBS Book Sec. 4.4). None where the surface is no such patch or a curve leaves its plane
    (beyond the surface's default tolerance)."""
    if surface.degree != (1, 1) or surface.shape != (2, 2) or (
            surface.weights is not None and np.ptp(surface.weights) > 0):
        return None
    p = surface.points
    tolerance = default_tolerance(surface)
    if np.linalg.norm(p[1, 1] - p[1, 0] - p[0, 1] + p[0, 0]) > tolerance:
        return None
    basis = np.stack([p[1, 0] - p[0, 0], p[0, 1] - p[0, 0]], axis=1)  # 3 x 2: S_s, S_t
    inverse = np.linalg.pinv(basis)
    (u0, u1), (v0, v1) = surface.domain
    loops = []
    for loop in model_loops:
        mapped = []
        for c in loop:
            st = (c.points - p[0, 0]) @ inverse.T
            if np.linalg.norm(p[0, 0] + st @ basis.T - c.points, axis=1).max() > tolerance:
                return None
            mapped.append(BSplineCurve(c.degree, c.knots, (u0, v0) + st * (u1 - u0, v1 - v0),
                                       c.weights, c.name))
        loops.append(mapped)
    return loops


def boundary_loop(domain: Rectangle) -> list[BSplineCurve]:
    """The domain's boundary, counter-clockwise, as four lines."""
    (u0, u1), (v0, v1) = domain
    corners = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
    return [BSplineCurve(1, [0, 0, 1, 1], [corners[i], corners[(i + 1) % 4]], name="boundary")
            for i in range(4)]


def read(
        path: str | os.PathLike, progress: Callable[[float], None] | None = None
) -> tuple[list[BSplineSurface | BSplineCurve], list[str]]:
    """(entities, report) of the IGES file at `path`: BSplineSurfaces (trimmed ones with their
    `trims`) and BSplineCurves, each with meta (source_format, source_entity, units,
    unit_scale, orientation); report lines name what was skipped and why. `progress(fraction)`
    is called as the entities are converted. InputError for a file that is not IGES, is
    truncated or corrupted, before any entity is made."""
    import pyiges  # noqa: F401  (imported here: the engine imports without it)
    path = os.fspath(path)
    try:
        with open(path, encoding="latin-1", newline=None) as handle:
            text = handle.read()
    except OSError as err:
        raise InputError(f"{path}: cannot read: {err.strerror or err}") from None
    meta = {"source_format": "iges", **units(path, _check_sections(path, text))}
    messages = io.StringIO()
    try:
        with contextlib.redirect_stdout(messages):
            doc = pyiges.read(path)
    except Exception as err:  # pyiges raises what its parsing meets (IndexError, KeyError...)
        raise InputError(f"{path}: a corrupted IGES file: pyiges cannot read it "
                         f"({type(err).__name__}: {err})") from None
    lost = re.findall(r"ending on line (\d+)", messages.getvalue())
    if lost:
        raise InputError(f"{path}: a corrupted IGES file: the parameters of {len(lost)} "
                         f"entities cannot be read (the first ends on line {lost[0]})")
    reader = _Reader(path, doc, meta)
    # the entities of their own: subordinate switch 00 (independent) or 02 (logically
    # dependent: a member of a group such as OpenCASCADE's 402 of a solid's faces), not 01 / 03
    # (physically dependent: parts of another entity, read through it)
    independent = [e for e in doc if (e.d.get("status_number") or 0) // 10000 % 100 in (0, 2)
                   and e.d["entity_type_number"] != 124]
    entities, skipped = [], Skipped()
    for index, e in enumerate(independent):
        kind = e.d["entity_type_number"]
        try:
            if kind == 144:
                made = [reader.trimmed(e)]
            elif kind == 143:
                made = [reader.bounded(e)]
            elif kind in (128, 120, 122):  # a surface on its natural bounds
                made = [reader.surface(e)]
            elif kind in CURVES:
                made = reader.curves(e)
            else:
                raise Skip("not geometry the engine reads")
        except Skip as why:
            skipped.add(_name(kind), why)
            continue
        for entity in made:
            entity.meta.update(meta, source_entity=f"D{e.sequence_number}",
                               orientation="as in the file (IGES has no face orientation "
                                           "flag on 128 / 144): S_u x S_v")
        entities += made
        if progress is not None and index % max(1, len(independent) // 10) == 0:
            progress(index / len(independent))
    fitted = sum("trims_fitted" in e.meta for e in entities)
    notes = [f"read {fitted} x entity 144 (trimmed surface) on a surface of revolution with a "
             f"trim fitted (a curve not along its angles, within {trim_loops.FIT_TOLERANCE:g} of "
             "its size: meta trims_fitted)"] if fitted else []
    untrimmed = sum("trims_not_read" in e.meta for e in entities)
    if untrimmed:
        notes.append(f"read {untrimmed} x entity 143 (bounded surface) on its natural bounds: "
                     "boundaries (141) with model-space curves only, no exact route onto the "
                     "surface's (u, v) (meta trims_not_read)")
    return entities, skipped.report() + notes


# ---------------------------------------------------------------------------------- writing

LINE_WIDTH = 72  # columns 1-72 hold a line's data, 73 its section letter, 74-80 its number
PARAMETER_WIDTH = 64  # Parameter Data: columns 1-64 data, 66-72 the Directory Entry pointer
DEPENDENT, PARAMETRIC = "00010000", "00010005"  # DE status numbers (Sec. 2.2.4.4.9): a
# physically dependent entity; one that is also 2-D parametric (entity use flag 05)
IGES_5_3 = 11  # Global parameter 23, the version flag
UNIT_FLAGS = {name: flag for flag, (name, _) in UNITS.items()}
UNIT_CODES = {1: "IN", 2: "MM", 4: "FT", 5: "MI", 6: "M", 7: "KM", 8: "MIL", 9: "UM", 10: "CM",
              11: "UIN"}


def hollerith(text: str) -> str:
    return f"{len(text)}H{text}"


def _reals(values) -> list[str]:
    return [real(v) for v in np.asarray(values, dtype=float).ravel().tolist()]


def surface_parameters(surface: BSplineSurface) -> list[str]:
    """Entity 128's parameters (Sec. 4.24): upper indices, degrees, flags (not closed, rational
    or polynomial, not periodic), knots, weights and points with the first index fastest, the
    knots' domain as the parameter range."""
    (n1, n2), (m1, m2) = surface.shape, surface.degree
    polynomial = surface.weights is None
    weights = np.ones((n1, n2)) if polynomial else surface.weights
    (u0, u1), (v0, v1) = surface.domain
    return ([str(n1 - 1), str(n2 - 1), str(m1), str(m2), "0", "0", str(int(polynomial)), "0",
             "0"] + _reals(surface.knots[0]) + _reals(surface.knots[1])
            + _reals(weights.T) + _reals(surface.points.transpose(1, 0, 2))
            + _reals([u0, u1, v0, v1]))


def curve_parameters(curve: BSplineCurve) -> list[str]:
    """Entity 126's parameters (Sec. 4.23); a 2-D curve (a trim in (u, v)) is planar at z = 0
    with the unit normal (0, 0, 1)."""
    n, planar = len(curve.points), curve.points.shape[1] == 2
    polynomial = curve.weights is None
    points = np.zeros((n, 3))
    points[:, :curve.points.shape[1]] = curve.points
    return ([str(n - 1), str(curve.degree), str(int(planar)), "0", str(int(polynomial)), "0"]
            + _reals(curve.knots) + _reals(np.ones(n) if polynomial else curve.weights)
            + _reals(points) + _reals(curve.domain) + (_reals([0, 0, 1]) if planar else []))


class Directory:
    """The entities of the file being written: (type, parameters, status), numbered as their
    Directory Entry's first line (1, 3, 5, ...)."""

    def __init__(self) -> None:
        self.entries = []

    def add(self, kind: int, parameters: list[str], status: str = "00000000") -> int:
        self.entries.append((kind, parameters, status))
        return 2 * len(self.entries) - 1

    def trimmed_surface(self, surface: BSplineSurface) -> None:
        """Entity 144 (Sec. 4.34) on a dependent 128: the outer loop and the holes as 142
        curves on the surface (Sec. 4.32) whose parameter-space curve B is the loop (a 126, or
        a 102 composite of 126s, Sec. 4.4) and with no model-space curve (C = 0, S(B) kept)."""
        base = self.add(128, surface_parameters(surface), DEPENDENT)
        boundaries = []
        for loop in surface.trims:
            pieces = [self.add(126, curve_parameters(c), PARAMETRIC) for c in loop]
            b = pieces[0] if len(pieces) == 1 else \
                self.add(102, [str(len(pieces))] + [str(p) for p in pieces], PARAMETRIC)
            boundaries.append(self.add(142, ["0", str(base), str(b), "0", "1"], DEPENDENT))
        self.add(144, [str(base), "1", str(len(boundaries) - 1), str(boundaries[0])]
                 + [str(b) for b in boundaries[1:]])


def _wrap(tokens: list[str], width: int) -> list[str]:
    """Tokens (each with its delimiter) on lines of at most `width` columns, never split."""
    lines, line = [], ""
    for token in tokens:
        if line and len(line) + len(token) > width:
            lines.append(line)
            line = ""
        line += token
    return lines + [line] if line else lines


def _delimited(fields: list[str]) -> list[str]:
    return [f + "," for f in fields[:-1]] + [fields[-1] + ";"]


def dumps(entities: Sequence[BSplineSurface | BSplineCurve], units: str | None,
          name: str = "model.igs", progress: Callable[[float], None] | None = None
          ) -> tuple[str, list[str]]:
    """(IGES 5.3 text, notes) of surfaces (128; trimmed ones as 144) and curves (126). Units:
    an engine unit name IGES has (UNIT_FLAGS) or None: metres, said in the notes."""
    notes = []
    if units is None:
        units = "m"
        notes.append("the entities have no units in their meta: the IGES file says metres (M)")
    if units not in UNIT_FLAGS:
        raise InputError(f"IGES has no unit {units!r} (its units: {', '.join(UNIT_FLAGS)})")
    directory = Directory()
    for index, entity in enumerate(entities):
        if isinstance(entity, BSplineCurve):
            directory.add(126, curve_parameters(entity))
        elif getattr(entity, "trims", None):
            directory.trimmed_surface(entity)
        else:
            directory.add(128, surface_parameters(entity))
        if progress is not None:
            progress((index + 1) / len(entities))
    largest = max((float(np.abs(e.points).max()) for e in entities), default=1.0)
    return file_text(directory, units, largest, name), notes


def file_text(directory: Directory, units: str, largest: float, name: str = "model.igs") -> str:
    """The fixed-format IGES 5.3 text (Sec. 2.1-2.2: Start, Global, Directory Entry, Parameter
    Data and Terminate sections) of the directory's entities, in `units` (UNIT_FLAGS), the
    largest coordinate `largest` (Global parameters 19-20: resolution and maximum)."""
    flag = UNIT_FLAGS[units]
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%d.%H%M%S")
    global_fields = ["1H,", "1H;", hollerith("offset_inspector"), hollerith(name),
                     hollerith("Offset Inspector"), hollerith("offset_inspector IGES writer"),
                     "32", "38", "6", "308", "15", hollerith("offset_inspector"), "1.0",
                     str(flag), hollerith(UNIT_CODES[flag]), "1", "1.0", hollerith(stamp),
                     real(1e-9 * max(largest, 1e-300)), real(largest), hollerith(""),
                     hollerith(""), str(IGES_5_3), "0", hollerith(stamp)]
    start = ["Offset Inspector: surfaces and curves as rational B-splines (IGES 5.3)"]
    global_lines = _wrap(_delimited(global_fields), LINE_WIDTH)
    directory_lines, parameter_lines = [], []
    for index, (kind, parameters, status) in enumerate(directory.entries):
        number = 2 * index + 1
        lines = _wrap(_delimited([str(kind)] + parameters), PARAMETER_WIDTH)
        first = len(parameter_lines) + 1
        parameter_lines += [f"{line:<{PARAMETER_WIDTH}} {number:>7}" for line in lines]
        directory_lines.append(f"{kind:>8}{first:>8}{0:>8}{0:>8}{0:>8}{0:>8}{0:>8}{0:>8}"
                               f"{status:>8}")
        directory_lines.append(f"{kind:>8}{0:>8}{0:>8}{len(lines):>8}{0:>8}{'':>8}{'':>8}"
                               f"{'':>8}{0:>8}")
    sections = (("S", start), ("G", global_lines), ("D", directory_lines),
                ("P", parameter_lines))
    out = [f"{line:<{LINE_WIDTH}}{letter}{i:>7}" for letter, lines in sections
           for i, line in enumerate(lines, start=1)]
    counts = "".join(f"{letter}{len(lines):>7}" for letter, lines in sections)
    out.append(f"{counts:<{LINE_WIDTH}}T{1:>7}")
    return "\n".join(out) + "\n"


not_written = spline_problem  # why IGES does not take an entity (cad.write asks)


def write(path: str | os.PathLike, entities: Sequence[BSplineSurface | BSplineCurve],
          units: str | None, progress: Callable[[float], None] | None = None) -> list[str]:
    """The IGES file of `dumps` at `path` (written whole or not at all); returns its notes.
    `progress(fraction)` as the entities are written."""
    from .exchange import write_atomic
    text, notes = dumps(entities, units, os.path.basename(os.fspath(path)), progress)
    write_atomic(path, text)
    return notes
