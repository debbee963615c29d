"""STEP files (ISO 10303-21 clear text, AP203 / AP214 geometry) into engine entities.

A small Part 21 reader of our own (steputils 0.1 is stale): the exchange structure (ISO
10303-21 Sec. 5-7: HEADER and DATA sections, entity instances `#n = NAME(...)` and complex
instances `#n = (A(...) B(...))`, strings, enumerations, lists, references, `$` and `*`)
becomes {id: {entity name: parameters}}. The geometry mapping (ISO 10303-42): every
ADVANCED_FACE (ISO 10303-514) whose face_geometry is a B_SPLINE_SURFACE_WITH_KNOTS (or the
complex instance with RATIONAL_B_SPLINE_SURFACE) becomes a BSplineSurface, multiplicities
expanded into complete knot vectors and counts checked against the control net; a face with
same_sense .F. has u and v swapped (exact) so that S_u x S_v is the face's normal. A face
whose bounds are its surface's own boundary (one loop whose edges' pcurves all lie on the
domain's boundary lines) has no trims; other bounds become its trimming loops in (u, v) where
the file gives them exactly in parameter space: each ORIENTED_EDGE's EDGE_CURVE is a
SURFACE_CURVE / SEAM_CURVE (or a PCURVE) with a PCURVE on the face's surface, whose
DEFINITIONAL_REPRESENTATION holds a 2-D B_SPLINE_CURVE_WITH_KNOTS (the rational complex form
too), POLYLINE or LINE (a LINE's ends: its neighbours' ends, or its intersection with the
neighbouring LINE); the edge runs along its curve when the ORIENTED_EDGE's orientation equals
the EDGE_CURVE's same_sense (ISO 10303-42 Sec. 4.4.5; of a SEAM_CURVE's two pcurves the one
with the face on its left), a FACE_BOUND with orientation .F.
reversed, the FACE_OUTER_BOUND first; every curve's ends must be its edge's vertices on the
surface. The loops are oriented and checked by formats.trims.prepare (closed, inside the
domain, not crossing: a face whose loops fail is skipped with the reason). A bound without a
PCURVE on the face's surface (or of another kind) leaves the face on its natural bounds, with
a counted report line saying its trims were not read. Analytic faces (PLANE, CYLINDRICAL_,
CONICAL_, SPHERICAL_, TOROIDAL_SURFACE) are exact rational NURBS with their bounds as trims
(formats.step_analytic, called from `read`); other surfaces are skipped and counted in the
report. Free curves (no face's bounds: a GEOMETRIC_CURVE_SET's, a wireframe representation's,
a wire body's edges) become 3-D BSplineCurves (`_Model.free_curve`), others counted. Units: the
LENGTH_UNIT of the file (SI_UNIT with its prefix, or a CONVERSION_BASED_UNIT named inch /
foot).

Writing (`dumps` / `write`, AP214): an ADVANCED_FACE per surface on its natural bounds, or a
trimmed one bounded by its loops, each edge a SURFACE_CURVE of its (u, v) pcurve and the exact
3-D curve S(c(t)) (splines.algebra.compose); the 3-D curves in a GEOMETRIC_CURVE_SET.
"""
from __future__ import annotations

import collections
import datetime
import os
import re
from collections.abc import Callable

import numpy as np

from ..splines.bspline import BSplineCurve, BSplineSurface, default_tolerance
from ..errors import InputError
from . import step_analytic, trims as trim_loops
from .cad import real, spline_problem
from .skips import Skip, Skipped, trimmed

START, END = "ISO-10303-21;", "END-ISO-10303-21;"
PREFIXES = {None: 1.0, "MILLI": 1e-3, "CENTI": 1e-2, "DECI": 0.1, "KILO": 1e3, "MICRO": 1e-6,
            "NANO": 1e-9}
PREFIX_NAMES = {None: "m", "MILLI": "mm", "CENTI": "cm", "DECI": "dm", "KILO": "km",
                "MICRO": "um", "NANO": "nm"}
CONVERTED = {"INCH": ("in", 0.0254), "FOOT": ("ft", 0.3048), "MIL": ("mil", 2.54e-5)}
BOUNDARY_TOLERANCE = 1e-9  # pcurves on the domain's boundary, relative to the domain's size
# (and a TRIMMED_CURVE's parameters at its basis curve's ends, relative to its domain's length)
CURVE_SETS = ("GEOMETRIC_CURVE_SET", "GEOMETRIC_SET")  # sets of free curves (ISO 10303-42)
CURVES = {"B_SPLINE_CURVE_WITH_KNOTS", "BEZIER_CURVE", "UNIFORM_CURVE", "QUASI_UNIFORM_CURVE",
          "POLYLINE", "TRIMMED_CURVE", "COMPOSITE_CURVE", "LINE", "CIRCLE", "ELLIPSE",
          "PARABOLA", "HYPERBOLA", "OFFSET_CURVE_3D", "SURFACE_CURVE", "SEAM_CURVE",
          "INTERSECTION_CURVE", "PCURVE", "EDGE_CURVE", "ORIENTED_EDGE"}  # ISO 10303-42
# curve entities (and the edges of a wire body): what a set or a wireframe holds as a curve

_TOKEN = re.compile(r"""\s*(?:
    (?P<string>'(?:[^']|'')*')
  | (?P<ref>\#\d+)
  | (?P<enum>\.[A-Z_][A-Z0-9_]*\.)
  | (?P<number>[+-]?(?:\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?))
  | (?P<keyword>!?[A-Za-z_][A-Za-z0-9_]*)
  | (?P<punct>[(),$*])
  | (?P<binary>"[0-9A-Fa-f]*")
)""", re.X)
_INSTANCE = re.compile(r"\s*#(\d+)\s*=\s*(.*)\Z", re.S)


class NoTrims(Exception):
    """A face's bounds this reader cannot take exactly in (u, v): the face keeps its natural
    bounds, and the reason goes into the report."""


class Ref(int):
    """A reference #n to another instance."""


class Enum(str):
    """An enumeration value .NAME. (the dots removed)."""


def _records(text):
    """The DATA section's instance texts, each without its ';' (strings and comments kept
    apart: a ';' inside a string does not end a record)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    out, start, quote = [], 0, False
    for match in re.finditer(r"[';]", text):
        c = match.group()
        if c == "'":
            quote = not quote
        elif c == ";" and not quote:
            out.append(text[start:match.start()])
            start = match.end()
    return out, text[start:]


def _parse_parameters(tokens, pos, where):
    """A parenthesised parameter list from tokens[pos] == '(': (list, next position)."""
    items = []
    pos += 1
    while True:
        if pos >= len(tokens):
            raise InputError(f"{where}: a parameter list is not closed")
        kind, value = tokens[pos]
        if kind == "punct" and value == ")":
            return items, pos + 1
        if kind == "punct" and value == "(":
            item, pos = _parse_parameters(tokens, pos, where)
        elif kind == "keyword":  # a typed parameter NAME(value)
            if pos + 1 >= len(tokens) or tokens[pos + 1] != ("punct", "("):
                raise InputError(f"{where}: {value} is not followed by its parameters")
            inner, pos = _parse_parameters(tokens, pos + 1, where)
            item = (value, inner)
        elif kind == "punct" and value in "$*":
            item, pos = None, pos + 1
        elif kind == "punct":
            raise InputError(f"{where}: an unexpected {value!r}")
        else:
            item, pos = _value(kind, value), pos + 1
        items.append(item)
        kind, value = tokens[pos] if pos < len(tokens) else ("end", "")
        if (kind, value) == ("punct", ","):
            pos += 1
        elif (kind, value) != ("punct", ")"):
            raise InputError(f"{where}: parameters must be separated by ',', got {value!r}")


def _value(kind, text):
    if kind == "number":
        return float(text) if any(c in text for c in ".eE") else int(text)
    if kind == "ref":
        return Ref(text[1:])
    if kind == "enum":
        return Enum(text[1:-1])
    if kind == "string":
        return text[1:-1].replace("''", "'")
    return text


def _tokens(text, where):
    tokens, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None or match.end() == pos:
            raise InputError(f"{where}: cannot read {text[pos:pos + 20].strip()!r}")
        tokens.append((match.lastgroup, match.group(match.lastgroup)))
        pos = match.end()
    return tokens


def parse(text: str, source: str = "input") -> dict[int, dict[str, list]]:
    """{instance id: {entity name: parameters}} of a Part 21 text (a complex instance has one
    entry per partial entity); InputError naming the source and instance for bad text."""
    head = text.lstrip("\ufeff").lstrip()
    if not head.startswith(START):
        raise InputError(f"{source}: not a STEP file (it does not start with {START!r})")
    if END not in text:
        raise InputError(f"{source}: the file is truncated: it has no {END!r}")
    data = re.search(r"\bDATA\s*(?:\([^;]*\))?\s*;(.*?)\bENDSEC\s*;", text, re.S)
    if data is None:
        raise InputError(f"{source}: the file has no complete DATA section")
    records, rest = _records(data.group(1))
    if rest.strip():
        raise InputError(f"{source}: the DATA section ends inside an instance")
    instances = {}
    for record in records:
        match = _INSTANCE.match(record)
        if match is None:
            raise InputError(f"{source}: {record.strip()[:40]!r} is not an instance #n = ...")
        number, body = int(match.group(1)), match.group(2)
        where = f"{source}: #{number}"
        tokens = _tokens(body, where)
        if tokens and tokens[0] == ("punct", "("):  # a complex instance
            parts, pos = {}, 1
            while pos < len(tokens) and tokens[pos] != ("punct", ")"):
                kind, name = tokens[pos]
                if kind != "keyword":
                    raise InputError(f"{where}: a complex instance lists {name!r}")
                params, pos = _parse_parameters(tokens, pos + 1, where)
                parts[name.upper()] = params
            if pos != len(tokens) - 1:
                raise InputError(f"{where}: the complex instance is not closed")
        else:
            if len(tokens) < 3 or tokens[0][0] != "keyword" or tokens[1] != ("punct", "("):
                raise InputError(f"{where}: expected NAME(...)")
            params, pos = _parse_parameters(tokens, 1, where)
            if pos != len(tokens):
                raise InputError(f"{where}: text after the parameters")
            parts = {tokens[0][1].upper(): params}
        if number in instances:
            raise InputError(f"{where}: defined twice")
        instances[number] = parts
    return instances


class _Model:
    def __init__(self, instances, source):
        self.instances, self.source = instances, source

    def get(self, ref, expected=None, by=""):
        parts = self.instances.get(int(ref)) if isinstance(ref, int) else None
        if parts is None:
            raise InputError(f"{self.source}: {by} refers to #{ref}, which is not in the file")
        if expected is not None:
            names = expected if isinstance(expected, tuple) else (expected,)
            if not any(n in parts for n in names):
                raise InputError(f"{self.source}: #{ref} is {'/'.join(parts)}, "
                                 f"expected {'/'.join(names)}")
        return parts

    def point(self, ref, by):
        (name, coordinates) = self.get(ref, "CARTESIAN_POINT", by)["CARTESIAN_POINT"]
        return [float(c) for c in coordinates]

    def surface(self, ref, label):
        parts = self.get(ref, by=label)
        where = f"{self.source}: #{ref}"
        if "B_SPLINE_SURFACE_WITH_KNOTS" not in parts:
            raise Skip(f"a face on {'/'.join(sorted(parts))}, not converted yet")
        knots_part = parts["B_SPLINE_SURFACE_WITH_KNOTS"]
        if "B_SPLINE_SURFACE" in parts:  # the complex (rational) form
            p, q, net = parts["B_SPLINE_SURFACE"][:3]
            mu, mv, ku, kv = knots_part[:4]
        else:
            _, p, q, net = knots_part[:4]
            mu, mv, ku, kv = knots_part[8:12]
        points = np.array([[self.point(r, f"#{ref}") for r in row] for row in net])
        if points.ndim != 3 or points.shape[2] != 3:
            raise InputError(f"{where}: its control points are not an nu x nv grid of 3-D points")
        weights = None
        if "RATIONAL_B_SPLINE_SURFACE" in parts:
            weights = np.array(parts["RATIONAL_B_SPLINE_SURFACE"][0], dtype=float)
        knots = []
        for axis, (mult, values, degree) in enumerate(((mu, ku, p), (mv, kv, q))):
            if len(mult) != len(values):
                raise InputError(f"{where}: {len(mult)} multiplicities for {len(values)} knots "
                                 f"in {'uv'[axis]}")
            full = np.repeat(np.array(values, dtype=float), np.array(mult, dtype=int))
            need = points.shape[axis] + int(degree) + 1
            if len(full) != need:
                raise InputError(f"{where}: degree {degree} and {points.shape[axis]} control "
                                 f"points in {'uv'[axis]} need {need} knots (with "
                                 f"multiplicities), the file gives {len(full)}")
            knots.append(full)
        return BSplineSurface((int(p), int(q)), knots, points, weights, f"step.{ref}")

    def natural_bounds(self, face, surface, label):
        """Whether the face's bounds are its surface's boundary: one loop, every edge's pcurve
        on this surface a line along a domain boundary (u or v at its end)."""
        bounds, basis = face[1], face[2]
        if len(bounds) != 1:
            return False
        bound = self.get(bounds[0], ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
        loop = self.get(next(iter(bound.values()))[1], "EDGE_LOOP", label)["EDGE_LOOP"]
        (u0, u1), (v0, v1) = surface.domain
        size = max(u1 - u0, v1 - v0)
        for oriented in loop[1]:
            edge = self.get(self.get(oriented, "ORIENTED_EDGE", label)["ORIENTED_EDGE"][3],
                            "EDGE_CURVE", label)["EDGE_CURVE"]
            geometry = self.get(edge[3], by=label)
            kind = next(iter(geometry))
            if kind not in ("SURFACE_CURVE", "SEAM_CURVE"):
                return False
            on_boundary = False
            for pcurve_ref in geometry[kind][2]:
                pcurve = self.get(pcurve_ref, by=label)
                if "PCURVE" not in pcurve or pcurve["PCURVE"][1] != basis:
                    continue
                representation = self.get(pcurve["PCURVE"][2], "DEFINITIONAL_REPRESENTATION",
                                          label)["DEFINITIONAL_REPRESENTATION"]
                for item in representation[1]:
                    on_boundary |= self._on_boundary(item, (u0, u1, v0, v1), size, label)
            if not on_boundary:
                return False
        return True

    def _on_boundary(self, ref, box, size, label):
        u0, u1, v0, v1 = box
        parts = self.get(ref, by=label)
        tolerance = BOUNDARY_TOLERANCE * size
        if "LINE" in parts:
            _, origin, vector = parts["LINE"]
            (x, y) = self.point(origin, label)[:2]
            direction = self.get(self.get(vector, "VECTOR", label)["VECTOR"][1], "DIRECTION",
                                 label)["DIRECTION"][1]
            dx, dy = (float(c) for c in direction[:2])
            along_v = abs(dx) <= tolerance and min(abs(x - u0), abs(x - u1)) <= tolerance
            along_u = abs(dy) <= tolerance and min(abs(y - v0), abs(y - v1)) <= tolerance
            return along_u or along_v
        if "B_SPLINE_CURVE_WITH_KNOTS" in parts or "B_SPLINE_CURVE" in parts:
            net = (parts.get("B_SPLINE_CURVE") or parts["B_SPLINE_CURVE_WITH_KNOTS"][1:])[1]
            points = np.array([self.point(r, label)[:2] for r in net])
            return any(np.abs(points[:, axis] - value).max() <= tolerance
                       for axis, value in ((0, u0), (0, u1), (1, v0), (1, v1)))
        return False


    def curve_2d(self, ref, label):
        """A pcurve's 2-D item: a BSplineCurve (B_SPLINE_CURVE_WITH_KNOTS, its rational complex
        form, POLYLINE), or ("line", origin, direction) for a LINE (its ends come from its
        neighbours in the loop)."""
        parts = self.get(ref, by=label)
        if "LINE" in parts:
            _, origin, vector = parts["LINE"]
            direction = self.get(self.get(vector, "VECTOR", label)["VECTOR"][1], "DIRECTION",
                                 label)["DIRECTION"][1]
            return ("line", np.array(self.point(origin, label)[:2]),
                    np.array([float(c) for c in direction[:2]]))
        if "POLYLINE" not in parts and "B_SPLINE_CURVE_WITH_KNOTS" not in parts:
            raise NoTrims(f"a pcurve of {'/'.join(sorted(parts))}")
        return self.spline_curve(ref, label, 2)

    def spline_curve(self, ref, label, dimension):
        """A B_SPLINE_CURVE_WITH_KNOTS (its rational complex form too: ISO 10303-42 Sec.
        4.3.4.29-31, multiplicities expanded, counts checked) or a POLYLINE (degree 1 through
        its points) as a BSplineCurve of its first `dimension` coordinates."""
        parts = self.get(ref, by=label)
        where = f"{self.source}: #{ref}"
        if "POLYLINE" in parts:
            points = np.array([self.point(r, label)[:dimension] for r in parts["POLYLINE"][1]])
            n = len(points)
            return BSplineCurve(1, np.r_[0.0, np.arange(n, dtype=float), n - 1.0], points,
                                name=f"step.{ref}")
        knots_part = parts["B_SPLINE_CURVE_WITH_KNOTS"]
        if "B_SPLINE_CURVE" in parts:  # the complex (rational) form
            degree, net = parts["B_SPLINE_CURVE"][:2]
            mult, values = knots_part[:2]
        else:
            _, degree, net = knots_part[:3]
            mult, values = knots_part[6:8]
        points = np.array([self.point(r, label)[:dimension] for r in net])
        if points.ndim != 2 or points.shape[1] != dimension:
            raise InputError(f"{where}: its control points are not {dimension}-D points")
        if len(mult) != len(values):
            raise InputError(f"{where}: {len(mult)} multiplicities for {len(values)} knots")
        knots = np.repeat(np.array(values, dtype=float), np.array(mult, dtype=int))
        if len(knots) != len(points) + int(degree) + 1:
            raise InputError(f"{where}: degree {degree} and {len(points)} control points need "
                             f"{len(points) + int(degree) + 1} knots (with multiplicities), "
                             f"the file gives {len(knots)}")
        weights = None
        if "RATIONAL_B_SPLINE_CURVE" in parts:
            weights = np.array(parts["RATIONAL_B_SPLINE_CURVE"][0], dtype=float)
        return BSplineCurve(int(degree), knots, points, weights, f"step.{ref}")

    def free_curve_refs(self, skipped):
        """The curves not bounding a face, in the file's order, each once: the elements of a
        GEOMETRIC_CURVE_SET / GEOMETRIC_SET, the curve items of a shape representation (an
        ISO 10303-43 REPRESENTATION whose name ends in SHAPE_REPRESENTATION: a wireframe's,
        not a pcurve's DEFINITIONAL_REPRESENTATION), the edges of a CONNECTED_EDGE_SET (a
        wire body's, ISO 10303-42 Sec. 4.5.9). An element of a set that is not a curve
        (a point, a surface) is counted in `skipped`."""
        found = {}
        for number, parts in sorted(self.instances.items()):
            for name, parameters in parts.items():
                if name in CURVE_SETS:
                    for ref in parameters[1]:
                        element = self.get(ref, by=f"{name} #{number}")
                        if set(element) & CURVES:
                            found.setdefault(int(ref), None)
                        else:
                            skipped.add(f"an element of a {name}",
                                        f"{'/'.join(sorted(element))}, not a curve: not read")
                elif name.endswith("SHAPE_REPRESENTATION") and len(parameters) == 3 \
                        and isinstance(parameters[1], list):  # (name, items, context)
                    for ref in parameters[1]:
                        if isinstance(ref, Ref) and set(self.get(ref, by=f"{name} #{number}")) \
                                & CURVES:
                            found.setdefault(int(ref), None)
                elif name == "CONNECTED_EDGE_SET":
                    for ref in parameters[1]:
                        found.setdefault(int(ref), None)
        return list(found)

    def free_curve(self, ref, label):
        """A curve not bounding a face as a 3-D BSplineCurve: a B-spline or POLYLINE
        (`spline_curve`), a TRIMMED_CURVE (Sec. 4.3.4.36) of one on its whole domain (its
        sense_agreement .F.: reversed), a SURFACE_CURVE / SEAM_CURVE's curve_3d, an EDGE_CURVE
        (Sec. 4.5.4) whose vertices are its curve's ends (same_sense .F.: reversed) or an
        ORIENTED_EDGE of one. Skip (the reason) for other curves and for parts of curves."""
        parts = self.get(ref, by=label)
        if "B_SPLINE_CURVE_WITH_KNOTS" in parts or "POLYLINE" in parts:
            return self.spline_curve(ref, label, 3)
        kind = next(iter(parts)) if len(parts) == 1 else "/".join(sorted(parts))
        p = parts.get(kind)
        if kind in ("SURFACE_CURVE", "SEAM_CURVE"):
            return self.free_curve(p[1], label)
        if kind == "ORIENTED_EDGE":
            curve = self.free_curve(p[3], label)
            return curve if str(p[4]) == "T" else trim_loops.reverse_curve(curve)
        if kind == "TRIMMED_CURVE":
            curve = self.free_curve(p[1], label)
            forward = str(p[4]) == "T"
            ends = curve.domain if forward else curve.domain[::-1]
            for trim, end in zip(p[2:4], ends):
                values = [v[1][0] for v in trim if isinstance(v, tuple)
                          and v[0] == "PARAMETER_VALUE"]
                points = [self.point(v, label) for v in trim if isinstance(v, Ref)]
                size = curve.domain[1] - curve.domain[0]
                if values and abs(float(values[0]) - end) > BOUNDARY_TOLERANCE * size or \
                        not values and (not points or np.linalg.norm(
                            np.subtract(points[0], curve.evaluate([end])[0]))
                            > default_tolerance(curve)):
                    raise Skip("a TRIMMED_CURVE on part of its basis curve, not read yet")
            return curve if forward else trim_loops.reverse_curve(curve)
        if kind == "EDGE_CURVE":
            curve = self.free_curve(p[3], label)
            vertices = [self.point(self.get(v, "VERTEX_POINT", label)["VERTEX_POINT"][1],
                                   label) for v in p[1:3]]
            ends = curve.evaluate(list(curve.domain if str(p[4]) == "T"
                                       else curve.domain[::-1]))
            if np.linalg.norm(ends - np.array(vertices), axis=1).max() > \
                    default_tolerance(curve):
                raise Skip("an edge on part of its curve, not read yet")
            return curve if str(p[4]) == "T" else trim_loops.reverse_curve(curve)
        raise Skip(f"a curve of {kind}, not read yet")

    def pcurves_on(self, geometry_ref, basis, label):
        """The 2-D curves (curve_2d: a BSplineCurve or a LINE's (kind, origin, direction)) of
        an edge's geometry that are pcurves on the surface `basis`, as the file runs them (a
        seam has two); None when the geometry is no SURFACE_CURVE / SEAM_CURVE / PCURVE."""
        geometry = self.get(geometry_ref, by=label)
        kind = next(iter(geometry))
        if kind in ("SURFACE_CURVE", "SEAM_CURVE"):
            refs = geometry[kind][2]
        elif kind == "PCURVE":
            refs = [geometry_ref]
        else:
            return None
        found = []
        for ref in refs:
            pcurve = self.get(ref, by=label)
            if "PCURVE" not in pcurve or pcurve["PCURVE"][1] != basis:
                continue
            representation = self.get(pcurve["PCURVE"][2], "DEFINITIONAL_REPRESENTATION",
                                      label)["DEFINITIONAL_REPRESENTATION"]
            found.append(self.curve_2d(representation[1][0], label))
        return found

    def edge_pcurves(self, oriented_ref, basis, label):
        """(candidates, start vertex, end vertex) of one ORIENTED_EDGE as the loop runs it: each
        candidate a pcurve on the surface `basis` (a seam has two) run along the edge."""
        oriented = self.get(oriented_ref, "ORIENTED_EDGE", label)["ORIENTED_EDGE"]
        edge = self.get(oriented[3], "EDGE_CURVE", label)["EDGE_CURVE"]
        forward = (str(oriented[4]) == "T") == (str(edge[4]) == "T")
        pcurves = self.pcurves_on(edge[3], basis, label)
        if pcurves is None:
            kind = next(iter(self.get(edge[3], by=label)))
            raise NoTrims(f"an edge on a {kind} without a PCURVE")
        candidates = []
        for item in pcurves:
            if isinstance(item, BSplineCurve):
                candidates.append(item if forward else trim_loops.reverse_curve(item))
            else:
                kind_, origin, direction = item
                candidates.append((kind_, origin, direction if forward else -direction))
        if not candidates:
            raise NoTrims("an edge without a PCURVE on the face's surface")
        vertices = [self.point(self.get(v, "VERTEX_POINT", label)["VERTEX_POINT"][1], label)
                    for v in edge[1:3]]
        return candidates, *(vertices if forward else vertices[::-1])

    def loop(self, loop_ref, surface, basis, label):
        """One EDGE_LOOP as a closed list of 2-D curves (LINE ends resolved; of a seam's
        pcurves the one with the face on its left, _inward); NoTrims when a curve's ends are
        not its edge's vertices."""
        loop = self.get(loop_ref, by=label)
        if "EDGE_LOOP" not in loop:
            raise NoTrims(f"a bound of {'/'.join(sorted(loop))}")
        edges = [self.edge_pcurves(r, basis, label) for r in loop["EDGE_LOOP"][1]]
        n = len(edges)

        def ends(item):
            if isinstance(item, BSplineCurve):
                return trim_loops.end_points(item)
            return None, None

        chosen = [c[0][0] for c in edges]
        (u0, u1), (v0, v1) = surface.domain
        centre = np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1)])
        for i, (candidates, _, _) in enumerate(edges):  # a seam: two pcurves on the surface
            if len(candidates) > 1:
                chosen[i] = max(candidates, key=lambda c: _inward(c, centre))
        curves = []
        for i, item in enumerate(chosen):
            if isinstance(item, BSplineCurve):
                curves.append(item)
                continue
            _, origin, direction = item
            start = ends(chosen[i - 1])[1]
            end = ends(chosen[(i + 1) % n])[0]
            if start is None:
                start = _intersection(chosen[i - 1], item)
            if end is None:
                end = _intersection(item, chosen[(i + 1) % n])
            if hasattr(surface, "on_line"):  # an analytic face: a seam's end at a pole, where
                # no edge runs (step_analytic), is its vertex's foot on the line
                start = surface.on_line(item, edges[i][1]) if start is None else start
                end = surface.on_line(item, edges[i][2]) if end is None else end
            if start is None or end is None:
                raise NoTrims("a LINE pcurve between LINEs parallel to it (its ends are not "
                              "given in (u, v))")
            curves.append(BSplineCurve(1, [0.0, 0.0, 1.0, 1.0], np.array([start, end]),
                                       name="step.line"))
        # every curve runs from its edge's start vertex to its end vertex, on the surface
        starts, finishes = (np.array(a) for a in zip(*(trim_loops.end_points(c) for c in curves)))
        uv = np.r_[starts, finishes]
        on_surface = surface.evaluate(uv[:, 0], uv[:, 1])
        vertices = np.array([e[1] for e in edges] + [e[2] for e in edges])
        miss = float(np.linalg.norm(on_surface - vertices, axis=1).max())
        if miss > default_tolerance(surface):
            raise NoTrims(f"a pcurve whose ends are {miss:.3g} from its edge's vertices (a "
                          "pcurve longer than its edge)")
        return curves

    def trims(self, face, surface, label):
        """The face's loops in (u, v), the outer bound first (FACE_OUTER_BOUND, else the loop
        enclosing the largest area), each run as its bound's orientation says."""
        loops, outer = [], None
        for bound_ref in face[1]:
            bound = self.get(bound_ref, ("FACE_OUTER_BOUND", "FACE_BOUND"), label)
            kind = "FACE_OUTER_BOUND" if "FACE_OUTER_BOUND" in bound else "FACE_BOUND"
            _, loop_ref, orientation = bound[kind]
            curves = self.loop(loop_ref, surface, face[2], label)
            if str(orientation) == "F":
                curves = trim_loops.reverse_loop(curves)
            if kind == "FACE_OUTER_BOUND":
                outer = len(loops)
            loops.append(curves)
        if outer is None:
            outer = int(np.argmax([abs(trim_loops.signed_area(lp)) for lp in loops]))
        return [loops[outer]] + loops[:outer] + loops[outer + 1:]


def _inward(item, centre):
    """How far the left of a pcurve (the face's side, ISO 10303-42: the face lies left of its
    bounds' edges seen from its normal) points towards the domain's centre, at the curve's
    middle (a LINE: at its origin): the seam's pcurve the loop runs is on the side it bounds."""
    if isinstance(item, BSplineCurve):
        point, tangent = item.derivatives([np.mean(item.domain)], 1)[:2, 0]
    else:
        _, point, tangent = item
    left = np.array([-tangent[1], tangent[0]])
    return float(np.dot(left, centre - point) / (np.linalg.norm(left) or 1.0))


def _intersection(a, b):
    """Where two LINE pcurves (kind, origin, direction) meet, or None when parallel (or when
    either is not a line)."""
    if isinstance(a, BSplineCurve) or isinstance(b, BSplineCurve):
        return None
    (_, p, d), (_, q, e) = a, b
    det = d[0] * e[1] - d[1] * e[0]  # Cramer's rule for p + s d = q + t e
    if abs(det) <= 1e-12 * np.linalg.norm(d) * np.linalg.norm(e):
        return None
    s = ((q - p)[0] * e[1] - (q - p)[1] * e[0]) / det
    return p + s * d


def _item_name(parts):
    """The name a REPRESENTATION_ITEM has in the file ('' for none): its first parameter, a
    complex instance's REPRESENTATION_ITEM part's."""
    parameters = parts.get("REPRESENTATION_ITEM") or (next(iter(parts.values()))
                                                      if len(parts) == 1 else [])
    return parameters[0] if parameters and isinstance(parameters[0], str) else ""


def units(model: _Model) -> dict[str, str | float | None]:
    """The file's length unit: the one its GLOBAL_UNIT_ASSIGNED_CONTEXT names first (a
    CONVERSION_BASED_UNIT's base metre is a LENGTH_UNIT too), else the first in the file."""
    assigned = [model.instances.get(int(ref), {}) for parts in model.instances.values()
                if "GLOBAL_UNIT_ASSIGNED_CONTEXT" in parts
                for ref in (parts["GLOBAL_UNIT_ASSIGNED_CONTEXT"][0] or [])
                if isinstance(ref, Ref)]
    for parts in assigned + list(model.instances.values()):
        if "LENGTH_UNIT" not in parts:
            continue
        if "SI_UNIT" in parts:
            prefix, name = parts["SI_UNIT"]
            prefix = str(prefix) if prefix is not None else None
            if str(name) == "METRE" and prefix in PREFIXES:
                return {"units": PREFIX_NAMES[prefix], "unit_scale": PREFIXES[prefix]}
        if "CONVERSION_BASED_UNIT" in parts:
            name = str(parts["CONVERSION_BASED_UNIT"][0]).upper()
            if name in CONVERTED:
                short, scale = CONVERTED[name]
                return {"units": short, "unit_scale": scale}
    return {"units": None, "unit_scale": None}


def read(path: str | os.PathLike, progress: Callable[[float], None] | None = None
         ) -> tuple[list[BSplineSurface | BSplineCurve], list[str]]:
    """(entities, report) of the STEP file at `path`: a BSplineSurface per ADVANCED_FACE read,
    with meta (source_format, source_entity, units, unit_scale, orientation), then a 3-D
    BSplineCurve per free curve (Model.free_curve_refs: not a face's bound; named as in the
    file, else step.#n); report lines name the faces and curves skipped and why. InputError
    for a file that is not STEP, truncated or corrupted, before any entity is made."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            text = handle.read()
    except OSError as err:
        raise InputError(f"{path}: cannot read: {err.strerror or err}") from None
    model = _Model(parse(text, path), path)
    meta = {"source_format": "step", **units(model)}
    faces = [(n, parts["ADVANCED_FACE"]) for n, parts in sorted(model.instances.items())
             if "ADVANCED_FACE" in parts]
    entities, skipped, untrimmed = [], Skipped(), collections.Counter()
    radians, fitted = step_analytic.angle_unit(model), 0
    for index, (number, face) in enumerate(faces):
        label = f"ADVANCED_FACE #{number}"
        try:
            if step_analytic.converts(model.get(face[2], by=label)):
                try:
                    surface = step_analytic.face_surface(model, face, label, radians)
                except NoTrims as why:  # an analytic surface has no natural bounds to keep
                    raise Skip(f"an analytic face whose bounds are not read: {why}") from None
                fitted += "trims_fitted" in surface.meta
            else:
                surface = model.surface(face[2], label)
                if not model.natural_bounds(face, surface, label):
                    try:
                        loops = model.trims(face, surface, label)
                    except NoTrims as why:
                        untrimmed[str(why)] += 1
                    else:
                        surface = trimmed(surface, loops, trim_loops.prepare)
        except Skip as why:
            skipped.add("ADVANCED_FACE", why)
            continue
        orientation = "S_u x S_v is the face's normal as in the file (same_sense .T.)"
        if str(face[3]) == "F":
            trims = getattr(surface, "trims", None)
            surface = surface.swapped()
            if trims:
                surface.trims = trim_loops.swap_uv(trims)
            orientation = ("the face's same_sense is .F.: u and v swapped, so S_u x S_v is "
                           "the face's normal")
        surface.meta.update(meta, source_entity=f"#{number}", orientation=orientation)
        entities.append(surface)
        if progress is not None:
            progress((index + 1) / len(faces))
    for ref in model.free_curve_refs(skipped):
        label = f"curve #{ref}"
        parts = model.get(ref, by=label)
        kind = "/".join(sorted(parts))
        try:
            curve = model.free_curve(ref, label)
        except Skip as why:
            skipped.add(kind, why)
            continue
        given = _item_name(parts)
        curve.name = given or f"step.{ref}"
        curve.meta.update(meta, source_entity=f"#{ref}")
        entities.append(curve)
    notes = [f"read {n} x ADVANCED_FACE on its natural bounds, its trims not read: {why}"
             for why, n in sorted(untrimmed.items())]
    if fitted:
        notes.append(f"read {fitted} x ADVANCED_FACE on an analytic surface with a "
                     f"{step_analytic.FITTED_NOTE} (a pcurve not along the surface's angles, "
                     f"fitted within {trim_loops.FIT_TOLERANCE:g} of its size: meta "
                     "trims_fitted)")
    return entities, skipped.report() + notes


# ---------------------------------------------------------------------------------- writing

SI_PREFIXES = {name: prefix for prefix, name in PREFIX_NAMES.items()}  # "mm" -> "MILLI"
MAX_CURVE_DEGREE = 25  # the highest B-spline degree of OpenCASCADE (Geom_BSplineCurve::
# MaxDegree), which drops a face with an edge curve above it: a trim edge whose exact 3-D
# curve would be of a higher degree is written as its PCURVE alone
CONVERSIONS = {short: (name, scale) for name, (short, scale) in CONVERTED.items()}


class _Instances:
    """The DATA section being written: instance texts numbered #1, #2, ... in order."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def add(self, text: str) -> str:
        self.lines.append(text)
        return f"#{len(self.lines)}"

    def point(self, coordinates) -> str:
        return self.add(f"CARTESIAN_POINT('',{_list(real(c) for c in coordinates)})")

    def direction(self, coordinates) -> str:
        return self.add(f"DIRECTION('',{_list(real(c) for c in coordinates)})")


def _list(items) -> str:
    return "(" + ",".join(items) + ")"


def _knot_fields(knots) -> tuple[str, str]:
    """(multiplicities, distinct knots) of a complete knot vector (exact repeats counted)."""
    values, counts = np.unique(np.asarray(knots, dtype=float), return_counts=True)
    return _list(str(int(n)) for n in counts), _list(real(k) for k in values)


def surface_instance(data: _Instances, surface: BSplineSurface) -> str:
    """B_SPLINE_SURFACE_WITH_KNOTS (ISO 10303-42), a rational surface as the complex instance
    with B_SPLINE_SURFACE and RATIONAL_B_SPLINE_SURFACE (its partial entities in alphabetical
    order, Part 21 Sec. 11.2.5.3); the form, closedness and self-intersection unspecified."""
    p, q = surface.degree
    net = _list(_list(data.point(x) for x in row) for row in surface.points.tolist())
    (mu, ku), (mv, kv) = _knot_fields(surface.knots[0]), _knot_fields(surface.knots[1])
    if surface.weights is None:
        return data.add(f"B_SPLINE_SURFACE_WITH_KNOTS('',{p},{q},{net},.UNSPECIFIED.,.F.,.F.,"
                        f".F.,{mu},{mv},{ku},{kv},.UNSPECIFIED.)")
    weights = _list(_list(real(w) for w in row) for row in surface.weights.tolist())
    return data.add(f"( BOUNDED_SURFACE() B_SPLINE_SURFACE({p},{q},{net},.UNSPECIFIED.,.F.,"
                    f".F.,.F.) B_SPLINE_SURFACE_WITH_KNOTS({mu},{mv},{ku},{kv},.UNSPECIFIED.) "
                    f"GEOMETRIC_REPRESENTATION_ITEM() RATIONAL_B_SPLINE_SURFACE({weights}) "
                    f"REPRESENTATION_ITEM('') SURFACE() )")


def curve_instance(data: _Instances, curve: BSplineCurve, name: str = "") -> str:
    """B_SPLINE_CURVE_WITH_KNOTS, a rational curve as its complex instance; `name` its
    REPRESENTATION_ITEM's name."""
    points = _list(data.point(x) for x in curve.points.tolist())
    multiplicities, knots = _knot_fields(curve.knots)
    name = _quoted(name)
    if curve.weights is None:
        return data.add(f"B_SPLINE_CURVE_WITH_KNOTS('{name}',{curve.degree},{points},"
                        ".UNSPECIFIED.,"
                        f".F.,.F.,{multiplicities},{knots},.UNSPECIFIED.)")
    weights = _list(real(w) for w in curve.weights.tolist())
    return data.add(f"( BOUNDED_CURVE() B_SPLINE_CURVE({curve.degree},{points},.UNSPECIFIED.,"
                    f".F.,.F.) B_SPLINE_CURVE_WITH_KNOTS({multiplicities},{knots},"
                    f".UNSPECIFIED.) CURVE() GEOMETRIC_REPRESENTATION_ITEM() "
                    f"RATIONAL_B_SPLINE_CURVE({weights}) REPRESENTATION_ITEM('{name}') )")


def boundary_curves(surface: BSplineSurface) -> list[tuple[BSplineCurve, tuple, tuple]]:
    """The four isocurves of the domain's boundary as exact B-spline curves, each with its
    pcurve's start (u, v) and direction: v = v0 and u = u1 run forwards, v = v1 and u = u0
    from their start too (the loop runs them reversed). Rows of the net once its knots are
    clamped (knot_ops.clamp: an exact knot insertion, NURBS Book A5.1)."""
    from ..splines.knot_ops import clamp
    clamped = clamp(surface)
    (u0, u1), (v0, v1) = surface.domain
    points, weights = clamped.points, clamped.weights
    rows = {"v0": (points[:, 0], None if weights is None else weights[:, 0], clamped.knots[0]),
            "u1": (points[-1], None if weights is None else weights[-1], clamped.knots[1]),
            "v1": (points[:, -1], None if weights is None else weights[:, -1],
                   clamped.knots[0]),
            "u0": (points[0], None if weights is None else weights[0], clamped.knots[1])}
    starts = {"v0": ((u0, v0), (1.0, 0.0)), "u1": ((u1, v0), (0.0, 1.0)),
              "v1": ((u0, v1), (1.0, 0.0)), "u0": ((u0, v0), (0.0, 1.0))}
    degrees = {"v0": surface.degree[0], "v1": surface.degree[0], "u0": surface.degree[1],
               "u1": surface.degree[1]}
    return [(BSplineCurve(degrees[k], rows[k][2], rows[k][0], rows[k][1], f"edge.{k}"),
             *starts[k]) for k in ("v0", "u1", "v1", "u0")]


def _oriented_edge(data: _Instances, basis: str, pcurve_context: str, space_curve: str | None,
                   pcurve_item: str, start: str, end: str, forward: bool) -> str:
    """ORIENTED_EDGE of an EDGE_CURVE from vertex `start` to `end` (same_sense .T.): a
    SURFACE_CURVE whose 3-D curve is `space_curve` and whose one PCURVE on the face's surface
    `basis` holds `pcurve_item` (ISO 10303-42 Sec. 4.5.4: the two the same curve, on the same
    parameter), or with no `space_curve` the PCURVE itself (a curve too, Sec. 4.5.4);
    `forward` .F.: the loop runs the edge from its end to its start."""
    representation = data.add(f"DEFINITIONAL_REPRESENTATION('',({pcurve_item}),"
                              f"{pcurve_context})")
    geometry = pcurve = data.add(f"PCURVE('',{basis},{representation})")
    if space_curve is not None:
        geometry = data.add(f"SURFACE_CURVE('',{space_curve},({pcurve}),.PCURVE_S1.)")
    edge = data.add(f"EDGE_CURVE('',{start},{end},{geometry},.T.)")
    return data.add(f"ORIENTED_EDGE('',*,*,{edge},{'.T.' if forward else '.F.'})")


def _natural_loop(data: _Instances, surface: BSplineSurface, basis: str,
                  pcurve_context: str) -> list[str]:
    """The oriented edges of the domain's boundary counter-clockwise in (u, v): the four
    boundary isocurves, each a SURFACE_CURVE with its LINE pcurve on the domain's boundary
    (what step.read's natural_bounds recognises)."""
    (u0, u1), (v0, v1) = surface.domain
    corners = surface.evaluate(np.array([u0, u1, u1, u0]), np.array([v0, v0, v1, v1]))
    vertices = [data.add(f"VERTEX_POINT('',{data.point(c)})") for c in corners.tolist()]
    ends = [(0, 1), (1, 2), (3, 2), (0, 3)]  # v0: 00 -> 10, u1: 10 -> 11, v1, u0 reversed
    oriented = []
    for (curve, start, direction), (a, b), forward in zip(boundary_curves(surface), ends,
                                                         (True, True, False, False)):
        vector = data.add(f"VECTOR('',{data.direction(direction)},1.)")
        line = data.add(f"LINE('',{data.point(start)},{vector})")
        oriented.append(_oriented_edge(data, basis, pcurve_context, curve_instance(data, curve),
                                       line, vertices[a], vertices[b], forward))
    return oriented


def _space_curve(data: _Instances, curve: BSplineCurve, surface: BSplineSurface) -> str | None:
    """The 3-D curve of a trim's edge: the surface along the (u, v) curve, exact
    (algebra.compose: degree k (p + q), on the pcurve's parameter), or None where that degree
    is above MAX_CURVE_DEGREE (the edge is then its PCURVE alone)."""
    from ..splines.algebra import compose
    if curve.degree * sum(surface.degree) > MAX_CURVE_DEGREE:
        return None
    return curve_instance(data, compose(curve, surface, f"{surface.name} edge"))


def _trim_loop(data: _Instances, surface: BSplineSurface, loop: trim_loops.Loop, basis: str,
               pcurve_context: str) -> list[str]:
    """The oriented edges of one trimming loop as it runs: an edge per (u, v) curve, from the
    vertex at its start to the next curve's start (the loop's own gaps, within its closure
    tolerance, stay in the pcurves), its PCURVE the curve itself (a 2-D
    B_SPLINE_CURVE_WITH_KNOTS) and its 3-D curve the surface along it (_space_curve)."""
    starts = np.array([trim_loops.end_points(c)[0] for c in loop])
    corners = surface.evaluate(starts[:, 0], starts[:, 1])
    vertices = [data.add(f"VERTEX_POINT('',{data.point(c)})") for c in corners.tolist()]
    return [_oriented_edge(data, basis, pcurve_context, _space_curve(data, curve, surface),
                           curve_instance(data, curve), vertices[i],
                           vertices[(i + 1) % len(loop)], True)
            for i, curve in enumerate(loop)]


def face_instances(data: _Instances, surface: BSplineSurface, pcurve_context: str) -> str:
    """ADVANCED_FACE (ISO 10303-514) on the surface, same_sense .T. (S_u x S_v is the face's
    normal; the face lies left of its bounds' edges seen from it, ISO 10303-42 Sec. 4.4.5). An
    untrimmed surface: one FACE_OUTER_BOUND, the natural boundary (_natural_loop). A trimmed
    one: its outer loop (counter-clockwise, formats.trims) the FACE_OUTER_BOUND, each hole
    (clockwise) a FACE_BOUND, all with orientation .T. (_trim_loop)."""
    basis = surface_instance(data, surface)
    loops = getattr(surface, "trims", None) or [None]
    bounds = []
    for index, loop in enumerate(loops):
        oriented = (_natural_loop(data, surface, basis, pcurve_context) if loop is None else
                    _trim_loop(data, surface, loop, basis, pcurve_context))
        edge_loop = data.add(f"EDGE_LOOP('',{_list(oriented)})")
        kind = "FACE_OUTER_BOUND" if index == 0 else "FACE_BOUND"
        bounds.append(data.add(f"{kind}('',{edge_loop},.T.)"))
    return data.add(f"ADVANCED_FACE('{_quoted(surface.name)}',{_list(bounds)},{basis},.T.)")


def _quoted(text: str) -> str:
    """A Part 21 string's content: ASCII, apostrophes doubled, backslashes escaped."""
    ascii_text = str(text).encode("ascii", "replace").decode("ascii")
    return ascii_text.replace("\\", "\\\\").replace("'", "''")


def _unit_instances(data: _Instances, units: str) -> str:
    """The LENGTH_UNIT: an SI_UNIT (metre with its prefix) or a CONVERSION_BASED_UNIT."""
    if units in SI_PREFIXES:
        prefix = SI_PREFIXES[units]
        return data.add(f"( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT("
                        f"{'.' + prefix + '.' if prefix else '$'},.METRE.) )")
    name, scale = CONVERSIONS[units]
    metre = data.add("( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT($,.METRE.) )")
    measure = data.add(f"LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE({real(scale)}),{metre})")
    exponents = data.add("DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.)")
    return data.add(f"( CONVERSION_BASED_UNIT('{name}',{measure}) LENGTH_UNIT() "
                    f"NAMED_UNIT({exponents}) )")


def not_written(entity: object) -> str | None:
    """Why this STEP writer does not take the entity (cad.write's question), or None."""
    if isinstance(entity, BSplineCurve) and entity.points.shape[1] != 3:
        return (f"a curve of {entity.points.shape[1]}-D points (a free STEP curve is 3-D: "
                "trims are written with their faces)")
    return spline_problem(entity)


def dumps(entities: list[BSplineSurface | BSplineCurve], units: str | None,
          name: str = "model.stp", progress: Callable[[float], None] | None = None
          ) -> tuple[str, list[str]]:
    """(Part 21 text, notes) of an AP214 (automotive_design) file: one product whose
    MANIFOLD_SURFACE_SHAPE_REPRESENTATION holds a SHELL_BASED_SURFACE_MODEL with an OPEN_SHELL
    per face (face_instances), and whose GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION
    holds the 3-D curves as a GEOMETRIC_CURVE_SET (ISO 10303-42 Sec. 4.5.27, each curve a
    B_SPLINE_CURVE_WITH_KNOTS named as the curve: what OpenCASCADE writes for a wire, without
    its TRIMMED_CURVE on the whole domain). Units: an engine unit name of PREFIX_NAMES /
    CONVERTED, or None: metres, said in the notes."""
    surfaces = [e for e in entities if not isinstance(e, BSplineCurve)]
    curves = [e for e in entities if isinstance(e, BSplineCurve)]
    notes = []
    if units is None:
        units = "m"
        notes.append("the entities have no units in their meta: the STEP file says metres")
    if units not in SI_PREFIXES and units not in CONVERSIONS:
        raise InputError(f"this STEP writer has no unit {units!r} (its units: "
                         f"{', '.join([*SI_PREFIXES, *CONVERSIONS])})")
    data = _Instances()
    context = data.add("APPLICATION_CONTEXT('core data for automotive mechanical design "
                       "processes')")
    data.add(f"APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',"
             f"2000,{context})")
    product_context = data.add(f"PRODUCT_CONTEXT('',{context},'mechanical')")
    product = data.add(f"PRODUCT('{_quoted(name)}','{_quoted(name)}','',({product_context}))")
    formation = data.add(f"PRODUCT_DEFINITION_FORMATION('','',{product})")
    definition_context = data.add(f"PRODUCT_DEFINITION_CONTEXT('part definition',{context},"
                                  "'design')")
    definition = data.add(f"PRODUCT_DEFINITION('design','',{formation},{definition_context})")
    shape = data.add(f"PRODUCT_DEFINITION_SHAPE('','',{definition})")
    length = _unit_instances(data, units)
    angle = data.add("( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) )")
    solid = data.add("( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() )")
    largest = max(float(np.abs(e.points).max()) for e in entities)
    uncertainty = data.add(f"UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE("
                           f"{real(1e-9 * max(largest, 1e-300))}),{length},"
                           "'distance_accuracy_value','confusion accuracy')")
    space = data.add(f"( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_"
                     f"CONTEXT(({uncertainty})) GLOBAL_UNIT_ASSIGNED_CONTEXT(({length},{angle},"
                     f"{solid})) REPRESENTATION_CONTEXT('3D','') )")
    plane = data.add("( GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT()"
                     " REPRESENTATION_CONTEXT('2D SPACE','') )")
    shells = []
    for index, surface in enumerate(surfaces):  # a face's exact edge curves: the long part
        shells.append(data.add(f"OPEN_SHELL('',({face_instances(data, surface, plane)}))"))
        if progress is not None:
            progress((index + 1) / len(entities))
    origin = data.add(f"AXIS2_PLACEMENT_3D('',{data.point((0, 0, 0))},"
                      f"{data.direction((0, 0, 1))},{data.direction((1, 0, 0))})")
    if surfaces:
        model = data.add(f"SHELL_BASED_SURFACE_MODEL('',{_list(shells)})")
        representation = data.add(f"MANIFOLD_SURFACE_SHAPE_REPRESENTATION('',({origin},"
                                  f"{model}),{space})")
        data.add(f"SHAPE_DEFINITION_REPRESENTATION({shape},{representation})")
    if curves:
        items = [curve_instance(data, curve, curve.name or "") for curve in curves]
        curve_set = data.add(f"GEOMETRIC_CURVE_SET('',{_list(items)})")
        wireframe = data.add(f"GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION('',("
                             f"{origin},{curve_set}),{space})")
        data.add(f"SHAPE_DEFINITION_REPRESENTATION({shape},{wireframe})")
        if progress is not None:
            progress(1.0)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    head = [START, "HEADER;", "FILE_DESCRIPTION(('Offset Inspector export'),'2;1');",
            f"FILE_NAME('{_quoted(name)}','{stamp}',(''),(''),'offset_inspector',"
            "'Offset Inspector','');",
            "FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));", "ENDSEC;", "DATA;"]
    body = [f"#{i} = {text};" for i, text in enumerate(data.lines, start=1)]
    return "\n".join(head + body + ["ENDSEC;", END]) + "\n", notes


def write(path: str | os.PathLike, entities: list[BSplineSurface | BSplineCurve],
          units: str | None, progress: Callable[[float], None] | None = None) -> list[str]:
    """The STEP file of `dumps` at `path` (written whole or not at all); returns its notes.
    `progress(fraction)` as the faces are written."""
    from .exchange import write_atomic
    text, notes = dumps(entities, units, os.path.basename(os.fspath(path)), progress)
    write_atomic(path, text)
    return notes
