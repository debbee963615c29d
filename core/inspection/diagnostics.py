"""Diagnostics of surfaces and their offsets, evaluated from the exact derivatives (numpy only).

Every function takes an engine surface (BSplineSurface or TriangularBezier) and parameters
(u, v) (flat arrays, e.g. a tessellation's uv) and returns one finite value per point:
- curvature: Gaussian K, mean H, principal kmin <= kmax (core.differential.curvatures), signed
  with respect to the unit normal S_u x S_v;
- cusp: d * kappa on the offset side (>= 1 where the offset at distance d folds);
- offset error: distance of an approximated offset from the exact offset S + d N, with the
  base's cusp indicator at the same base points (where the offset result itself folds);
- joins: gap and crease angle along the common boundaries of several surfaces;
- zebra: reflection-line stripes (reflection_angle: their phase phi, with exact derivatives
  for judging joins: G1 kinks them, C0 breaks them); draft: the angle of the surface against a
  pull direction.

Degenerate points (first fundamental form singular: poles, collapsed edges) get the values of a
parameter nudged a tiny step into the surface and are marked (`Evaluation.degenerate`): never
NaN. `inspect` tessellates a group of entities and computes the attributes of docs/DESIGN.md's
attribute table for one diagnostic; core.inspection.scales maps them to colours.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from . import tessellate
from ..splines import differential
from ..splines.differential import normal_derivatives
from ..splines.bspline import BSplineSurface, bounding_box_diagonal
from ..splines.entities import Entity
from ..splines.triangular import TriangularBezier
from ..errors import InputError
from ..formats.exchange import source_names
from ..geometry.nearest import footpoints
from ..splines.types import ArrayLike, Derivatives, Indices, Mask, Parameters, Points, Values

NUDGE = 1e-5              # step into the surface (fraction of the way to the parameter centre)
SINGULAR = differential.SINGULAR_METRIC  # EG - F^2 below this * max(|S_u|^2, |S_v|^2)^2: singular

# diagnostic -> the attributes it writes; the first is the one shown (oi_color)
ATTRIBUTES = {
    "CURVATURE": ("oi_gauss", "oi_mean", "oi_kmin", "oi_kmax"),
    "CUSP": ("oi_cusp", "oi_kmin", "oi_kmax"),  # kmin, kmax: oi_cusp at another d, live
    "OFFSET_ERROR": ("oi_offset_error", "oi_cusp"),  # oi_cusp: the base's d * kappa
    "CREASE": ("oi_crease_deg",),
    "GAP": ("oi_gap",),
    "ZEBRA": ("oi_zebra",),
    "DRAFT": ("oi_draft_deg",),
}

Surface = BSplineSurface | TriangularBezier  # what is inspected (curves are skipped)


def diagnostic_name(name: str) -> str:
    """The canonical diagnostic name (CURVATURE, CUSP, ...) of a user's spelling, or InputError."""
    key = str(name).strip().upper().replace("-", "_").replace(" ", "_")
    if key not in ATTRIBUTES:
        raise InputError(f"unknown diagnostic '{name}' (choose from "
                         f"{', '.join(n.lower() for n in ATTRIBUTES)})")
    return key


# ---------------------------------------------------------------- derivatives, nudged

def parameter_centre(surface: Surface) -> Parameters:
    """A parameter inside the surface: the domain centre, or the triangle's centroid."""
    if surface.kind == "triangular_bezier":
        return np.array([1.0 / 3.0, 1.0 / 3.0])
    (u0, u1), (v0, v1) = surface.domain
    return np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1)])


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def singular_parameters(ders: Derivatives) -> Mask:
    """Mask of the points where the first fundamental form EG - F^2 vanishes (poles, collapsed
    edges): relative to the largest |S_u|^2, |S_v|^2 of the set."""
    su, sv = ders[1, 0], ders[0, 1]
    e, f, g = _dot(su, su), _dot(su, sv), _dot(sv, sv)
    scale = max(float(np.max(e, initial=0.0)), float(np.max(g, initial=0.0)), 1e-300)
    return e * g - f * f <= SINGULAR * scale * scale


@dataclass
class Evaluation:
    """Second-order derivatives at (u, v), those of the nudged parameters where singular.

    points (m, 3) exact; normals (m, 3) the exact (limit) unit normals; ders (3, 3, m, 3) for
    curvature (nudged where `degenerate`); degenerate (m,) singular parameter at (u, v)."""
    points: np.ndarray
    normals: np.ndarray
    ders: np.ndarray
    degenerate: np.ndarray


def evaluate(surface: Surface, u: Parameters, v: Parameters) -> Evaluation:
    """Evaluation of `surface` at the flat parameter arrays u, v."""
    u, v = np.atleast_1d(np.asarray(u, float)), np.atleast_1d(np.asarray(v, float))
    ders = surface.derivatives(u, v, 2)
    if surface.kind == "triangular_bezier":
        normals, undefined = surface.normals(u, v)
    else:
        normals, undefined, _ = surface.normals(u, v, ders=ders)
    points = ders[0, 0].copy()
    singular = singular_parameters(ders) | undefined
    if np.any(singular):
        centre = parameter_centre(surface)
        nu = u[singular] + NUDGE * (centre[0] - u[singular])
        nv = v[singular] + NUDGE * (centre[1] - v[singular])
        ders = ders.copy()
        ders[:, :, singular] = surface.derivatives(nu, nv, 2)
        nudged_normals, _ = differential.unit_normals(ders[:, :, singular])
        normals = normals.copy()
        normals[undefined] = nudged_normals[undefined[singular]]
    return Evaluation(points=points, normals=normals, ders=ders, degenerate=singular)


# ---------------------------------------------------------------- curvature and cusps

def curvature(evaluation: Evaluation) -> tuple[Values, Values, Values, Values]:
    """(K, H, kmin, kmax) signed with respect to the normal (differential.curvatures: K =
    (LN - M^2)/(EG - F^2), H = (EN - 2FM + GL)/(2(EG - F^2))), from the nudged derivatives at
    degenerate points, oriented like the exact (limit) normal there."""
    nudged_normals, _ = differential.unit_normals(evaluation.ders)
    flip = np.where(_dot(nudged_normals, evaluation.normals) < 0, -1.0, 1.0)
    k, h, kmin, kmax = differential.curvatures(evaluation.ders, nudged_normals)
    # reversing the normal keeps K, negates H and swaps kmin <-> -kmax
    h = flip * h
    kmin, kmax = np.where(flip > 0, kmin, -kmax), np.where(flip > 0, kmax, -kmin)
    return k, h, kmin, kmax


def cusp_indicator(kmin: Values, kmax: Values, distance: float | Values) -> Values:
    """d * kappa on the offset side, >= 1 where the offset S + d N folds.

    With the shape operator N_u = -W S_u (Weingarten; L = S_uu . N = -S_u . N_u), along a
    principal direction of curvature k: (S + d N)_u = (1 - d k) S_u, so the offset is singular
    where d k = 1 and reversed (a local loop) beyond. The relevant curvature is the one making
    d k largest: max(d kmin, d kmax). (Outward sphere of radius r: k = -1/r, folds at d = -r.)
    """
    distance = np.asarray(distance, float)
    return np.maximum(distance * kmin, distance * kmax)


# ---------------------------------------------------------------- offset error

def keeps_parameterisation(result: Entity) -> bool:
    """Whether an offset result is parameterised like its base (A(u, v) ~ S(u, v) + d N(u, v)),
    as its meta says (Elber-Cohen's approximation refines the base's knots)."""
    meta = result.meta
    return bool(meta.get("same_parameterisation") or meta.get("parameterisation") == "source"
                or meta.get("method") == "elber")


def base_parameters(result: Entity, base: Surface, u: Parameters, v: Parameters, approx: Points,
                    distance: float, same_parameter: bool | None = None) -> Parameters:
    """(m, 2) parameters on the base of the result's points approx = A(u, v): the same (u, v)
    when the method keeps the base's parameterisation, else those of the closest points of
    the exact offset S + d N to A(u, v) (footpoints with the distance)."""
    if same_parameter is None:
        same_parameter = keeps_parameterisation(result)
    if same_parameter:
        return np.column_stack([u, v])
    return footpoints(base, approx, distance=distance)


def offset_measures(result: Entity, base: Surface, u: Parameters, v: Parameters, distance: float,
                    same_parameter: bool | None = None) -> tuple[Values, Values]:
    """(error, cusp) at the result's parameters (u, v), both from the base evaluated at the
    base parameters of A(u, v) (base_parameters):
    error = |A(u, v) - (S + d N)| (the quantity Elber-Cohen bound, Eq. 1 of their paper, when
    the parameters are the same); cusp = the base's d * kappa there (cusp_indicator): >= 1
    where this offset folds, so a cusp area measured on the offset's own mesh."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    approx = result.derivatives(u, v, 0)[0, 0]
    st = base_parameters(result, base, u, v, approx, distance, same_parameter)
    exact = evaluate(base, st[:, 0], st[:, 1])
    _, _, kmin, kmax = curvature(exact)
    error = np.linalg.norm(approx - exact.points - distance * exact.normals, axis=-1)
    return error, cusp_indicator(kmin, kmax, distance)


def offset_error(result: Entity, base: Surface, u: Parameters, v: Parameters, distance: float,
                 same_parameter: bool | None = None) -> Values:
    """|A(u, v) - (S + d N)| at the result's parameters (u, v) (offset_measures)."""
    return offset_measures(result, base, u, v, distance, same_parameter)[0]


# ---------------------------------------------------------------- joins: gap and crease

def reference_of(entity: Entity, bases: Mapping[str, Entity]) -> Entity:
    """The surface whose edges an entity keeps: its base for an offset result (meta method and
    source, found in `bases`), else the entity itself."""
    if "method" in entity.meta:
        for name in source_names(entity):
            if name in bases and bases[name] is not entity:
                return bases[name]
    return entity


def edge_vertices(surface: BSplineSurface, edge: tuple[int, int], uv: Parameters) -> Indices:
    """Indices of the parameters lying on an edge (direction, side) of core.boundary."""
    direction, side = edge
    return np.flatnonzero(uv[:, direction] == surface.domain[direction][side])


def join_measures(surfaces: Sequence[Surface], params: Sequence[Parameters],
                  bases: Mapping[str, Entity] | None = None) -> list[tuple[Values, Values, Mask]]:
    """Gap and crease angle along the common boundaries of the surfaces, per point.

    surfaces: list of entities; params: list of (m_i, 2) parameters of each (its mesh
    vertices); bases: {name: entity} the sources of offset results. The common boundaries are
    found exactly (core.boundary.find_common_boundary, Satoh et al. Sec. 3.1) on the surfaces'
    references (an offset result keeps its base's edges, so a gap between two offsets is still
    found where their bases join); every point on such an edge is matched with the nearest
    point of the other surface's edge (core.boundary.nearest_on_edge): gap = the distance,
    crease = the angle between the unit normals, oriented consistently across the edge (0 to
    180 degrees: a flipped surface's normal is turned round first). A clamped closed surface
    is also measured across its own seam (core.boundary.seams).
    Returns per surface (gap (m_i,), crease (m_i,), joined (m_i,) mask); zero off the joins.
    Triangular patches take no part."""
    out = [(np.zeros(len(p)), np.zeros(len(p)), np.zeros(len(p), dtype=bool)) for p in params]
    for i, j, common in _joins(surfaces, bases or {}):
        for (a, b), (edge_a, edge_b) in (((i, j), (common.edge_a, common.edge_b)),
                                         ((j, i), (common.edge_b, common.edge_a))):
            _measure_edge(surfaces[a], params[a], edge_a, surfaces[b], edge_b, out[a])
    return out


def _joins(surfaces, bases):
    """(i, j, common boundary) of every two B-spline surfaces that join (found on their
    references), and (i, i, seam) of every closed one."""
    from ..geometry import boundary
    references = {i: reference_of(s, bases) for i, s in enumerate(surfaces)
                  if s.kind == "bspline_surface"}
    indices = list(references)
    # (boundary.common_boundaries: only the pairs whose corners can coincide are matched), in
    # the order of a search over all pairs
    partners = {i: [] for i in indices}
    for k, m, common in boundary.common_boundaries([references[i] for i in indices]):
        partners[indices[k]].append((indices[m], common))
    for i, reference in references.items():
        for j, common in partners[i]:
            yield i, j, common
        for seam in boundary.seams(reference):
            yield i, i, seam


def _measure_edge(surface, uv, edge, other, other_edge, out):
    """Gap and crease at the points of `surface` on `edge` against `other`'s edge."""
    from ..geometry import boundary
    where = edge_vertices(surface, edge, uv)
    if len(where) == 0:
        return
    here = evaluate(surface, uv[where, 0], uv[where, 1])
    t, distance = boundary.nearest_on_edge(other, other_edge, here.points)
    there = evaluate(other, *boundary.edge_parameters(other, other_edge, t))
    gap, crease, joined = out
    gap[where] = distance
    crease[where] = boundary.crease_deg(here.normals, _edge_tangent(here, edge), edge,
                                        there.normals, _edge_tangent(there, other_edge),
                                        other_edge)
    joined[where] = True


def _edge_tangent(evaluation, edge):
    """The derivative along an edge: S_v on u = const edges, S_u on v = const ones."""
    return evaluation.ders[0, 1] if edge[0] == 0 else evaluation.ders[1, 0]


# ---------------------------------------------------------------- zebra and draft

def _unit(vector, what):
    vector = np.asarray(vector, float)
    length = float(np.linalg.norm(vector))
    if vector.shape != (3,) or not np.isfinite(length) or length == 0:
        raise InputError(f"{what} must be a non-zero 3D vector, got {vector.tolist()}")
    return vector / length


def stripe_frame(axis: ArrayLike) -> tuple[Points, Points, Points]:
    """(a, e1, e2): the unit stripe direction a and two unit vectors completing a right-handed
    frame about it (the reflection angle is measured in the plane of e1, e2)."""
    axis = _unit(axis, "zebra stripe direction")
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return axis, e1, np.cross(axis, e1)


def _reflected_coordinates(normals, view, axis):
    """(V, e1, e2, x, y): the unit view V and the coordinates x = R.e1, y = R.e2 of the
    reflected ray R = V - 2 (V.N) N in the plane normal to the stripe direction."""
    view = _unit(view, "zebra view direction")
    _, e1, e2 = stripe_frame(axis)
    reflected = view - 2.0 * (normals @ view)[:, None] * normals
    return view, e1, e2, reflected @ e1, reflected @ e2


def reflection_angle(normals: Points, view: ArrayLike = (0.0, 1.0, 0.0),
                     axis: ArrayLike = (0.0, 0.0, 1.0)) -> Values:
    """phi = atan2(R.e2, R.e1): the angle around `axis` of the reflected view ray R = V - 2 (V.N) N
    (V the unit view direction, from the eye into the scene). zebra() paints an environment of
    parallel light lines along the axis, evenly spaced in this angle: its stripes are level
    lines of phi. Where R is parallel to the axis, phi = 0 (atan2(0, 0))."""
    *_, x, y = _reflected_coordinates(normals, view, axis)
    return np.arctan2(y, x)


def reflection_angle_derivatives(
        ders: Derivatives, view: ArrayLike = (0.0, 1.0, 0.0), axis: ArrayLike = (0.0, 0.0, 1.0)
) -> tuple[Values, Values, Values]:
    """(phi, phi_u, phi_v): the reflection angle of the normal S_u x S_v / |S_u x S_v| and its
    exact parameter derivatives (regular points): R_x = -2 ((V.N_x) N + (V.N) N_x) with N_x of
    normal_derivatives, and phi_x = (x R_x.e2 - y R_x.e1) / (x^2 + y^2) (derivative of
    atan2(y, x)). The stripe phase is stripes * phi: across a G1 join phi is continuous and
    its derivative jumps where the normal curvature does; across a C0 (creased) join phi
    itself jumps."""
    normals, *normal_rates = normal_derivatives(ders)
    view, e1, e2, x, y = _reflected_coordinates(normals, view, axis)
    facing = normals @ view
    radius2 = np.maximum(x * x + y * y, 1e-300)
    rates = []
    for n_x in normal_rates:
        r_x = -2.0 * ((n_x @ view)[:, None] * normals + facing[:, None] * n_x)
        rates.append((x * (r_x @ e2) - y * (r_x @ e1)) / radius2)
    return np.arctan2(y, x), rates[0], rates[1]


# Zebra light lines default to the picture plane, ZEBRA_TILT_DEG from its vertical. Light lines
# along the vertical give, on upright shapes of revolution (the bottle, the teapot's body),
# stripes along the meridians that ignore the meridian curvature, which is what jumps at their
# ring-shaped joins (the bottle's G1 join: a median stripe kink of 2 degrees); horizontal ones
# run parallel to those rings where they face the eye. At 60 degrees the stripes cross the rings
# obliquely and bend where the curvature jumps (the bottle: a median kink of 11 degrees,
# tests/blender/test_inspect_batch.py) and still cross vertical seams.
ZEBRA_TILT_DEG = 60.0


def picture_plane_direction(view: ArrayLike, tilt_deg: float = ZEBRA_TILT_DEG,
                            up: ArrayLike | None = None) -> tuple[float, ...]:
    """The unit direction perpendicular to `view` (from the eye into the scene) turned tilt_deg
    from the picture's up towards its right (view x up). The picture's up: `up` (a 3D view's
    own, which may be rolled) projected into the picture plane, else world +z projected (as an
    upright camera keeps it; world +y for a view straight down or up)."""
    view = _unit(view, "view direction")
    candidates = [] if up is None else [_unit(up, "view up direction")]
    candidates += [np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])]
    for world_up in candidates:
        up = world_up - (world_up @ view) * view
        if np.linalg.norm(up) >= 0.045:  # not (nearly) along the view: within 87.4 degrees
            break
    up /= np.linalg.norm(up)
    tilt = np.radians(tilt_deg)
    return tuple(float(c) for c in np.cos(tilt) * up + np.sin(tilt) * np.cross(view, up))


ZEBRA_STRIPES = 12  # light stripes around the stripe direction, unless told


@dataclass(frozen=True)
class ZebraLight:
    """The environment the zebra stripes reflect: view (unit, from the eye into the scene),
    axis (unit direction of the light lines), stripes (their count around the axis). zebra()
    paints it per vertex; bridge.zebra_shader evaluates the same formula per pixel."""
    view: tuple
    axis: tuple
    stripes: int


def zebra_light(view: ArrayLike = (0.0, 1.0, 0.0), axis: ArrayLike | None = None,
                stripes: int = ZEBRA_STRIPES, up: ArrayLike | None = None) -> ZebraLight:
    """The ZebraLight of these options, checked: light lines along `axis`, by default
    picture_plane_direction(view, up=up); InputError for a zero direction or a stripe count
    that is not a positive integer."""
    if not (isinstance(stripes, (int, np.integer)) and stripes >= 1):
        raise InputError(f"zebra: stripe count must be a positive integer, got {stripes!r}")
    view = _unit(view, "zebra view direction")
    axis = picture_plane_direction(view, up=up) if axis is None else axis
    axis = _unit(axis, "zebra stripe direction")
    return ZebraLight(tuple(float(c) for c in view), tuple(float(c) for c in axis),
                      int(stripes))


def zebra(normals: Points, view: ArrayLike = (0.0, 1.0, 0.0), axis: ArrayLike = (0.0, 0.0, 1.0),
          stripes: int = ZEBRA_STRIPES) -> Values:
    """Reflection lines of an environment of parallel light lines along `axis` (as Rhino's
    Zebra): 0.5 + 0.5 cos(stripes * phi), phi = reflection_angle(normals, view, axis).
    A C0 join breaks the stripes (phi jumps), G1 kinks them (phi's derivative across the join
    jumps with the curvature), G2 keeps them smooth. Values in [0, 1]."""
    if not (isinstance(stripes, (int, np.integer)) and stripes >= 1):
        raise InputError(f"zebra: stripe count must be a positive integer, got {stripes!r}")
    return 0.5 + 0.5 * np.cos(stripes * reflection_angle(normals, view, axis))


def draft_angle(normals: Points, pull: ArrayLike = (0.0, 0.0, 1.0)) -> Values:
    """Draft angle in degrees: 90 - angle(N, pull) = asin(N . pull): 0 on walls parallel to the
    pull, positive where the surface faces the pull direction, negative (undercut) opposite."""
    pull = _unit(pull, "pull direction")
    return np.degrees(np.arcsin(np.clip(normals @ pull, -1.0, 1.0)))


# ---------------------------------------------------------------- inspection meshes

SURFACE_RESOLUTION = 8    # mesh samples per knot span ...
VERTEX_BUDGET = 40000     # ... fewer on surfaces with many spans: about this many vertices
TRIANGLE_RESOLUTION = 16  # mesh samples per edge of a triangular patch


@dataclass
class Inspection:
    """A mesh of several entities with their per-vertex owner: mesh (tessellate.Tessellation),
    entities (list), owner (V,) entity index of each vertex."""
    mesh: tessellate.Tessellation
    entities: list
    owner: np.ndarray

    def parts(self) -> Iterator[tuple[Entity, Indices, Parameters]]:
        """(entity, vertex indices, (m, 2) parameters) per entity."""
        for entity, where in zip(self.entities, self.vertex_groups()):
            yield entity, where, self.mesh.uv[where]

    def vertex_groups(self) -> list[Indices]:
        """The vertex indices (ascending) of each entity, in one sort (not a scan per entity)."""
        order = np.argsort(self.owner, kind="stable")
        bounds = np.searchsorted(self.owner[order], np.arange(len(self.entities) + 1))
        return [order[bounds[i]:bounds[i + 1]] for i in range(len(self.entities))]


def surfaces_of(entities: Iterable[Entity]) -> list[Surface]:
    return [e for e in entities if e.kind in ("bspline_surface", "triangular_bezier")]


def span_resolution(surface: BSplineSurface, resolution: int = SURFACE_RESOLUTION,
                    budget: int = VERTEX_BUDGET) -> int:
    """Samples per knot span: `resolution`, lowered (to 1 at least) so that the mesh has
    about `budget` vertices at most."""
    spans = np.prod([len(np.unique(k[(k >= lo) & (k <= hi)])) - 1
                     for k, (lo, hi) in zip(surface.knots, surface.domain)])
    return int(max(1, min(resolution, np.floor(np.sqrt(budget / max(spans, 1))))))


def inspection_mesh(entities: Iterable[Entity], resolution: int = SURFACE_RESOLUTION) -> Inspection:
    """The merged tessellation of the surfaces among `entities` (curves are skipped)."""
    surfaces = _inspected(entities)
    return _tessellated(surfaces, [TRIANGLE_RESOLUTION if s.kind == "triangular_bezier"
                                   else span_resolution(s, resolution) for s in surfaces])


def _inspected(entities):
    surfaces = surfaces_of(entities)
    if not surfaces:
        raise InputError("nothing to inspect: no NURBS surface given")
    return surfaces


def _tessellated(surfaces, resolutions):
    """The Inspection of the surfaces, each at its resolution (samples per knot span, (ru, rv)
    or one for both; a triangular patch's steps per edge)."""
    parts = [tessellate.tessellate_triangular(s, r) if s.kind == "triangular_bezier"
             else tessellate.tessellate_surface(s, r) for s, r in zip(surfaces, resolutions)]
    owner = np.concatenate([np.full(len(p.vertices), i) for i, p in enumerate(parts)])
    return Inspection(mesh=tessellate.merge(parts), entities=surfaces, owner=owner)


# Zebra meshes for vertex colours (Workbench, Solid shading): fine enough that a stripe edge
# steps at most ZEBRA_STEP_PX pixels where the pictures show the entities' bounding-box diagonal
# across at most ZEBRA_PIXELS_PER_DIAGONAL pixels (the batch frames the box into 0.66 of a
# 960x540 picture: its diagonal stays within the picture's width).
ZEBRA_STEP_PX = 1.0
ZEBRA_PIXELS_PER_DIAGONAL = 960.0
ZEBRA_ESTIMATE_SAMPLES = 8    # samples per span where the phase rates are measured
ZEBRA_VERTEX_BUDGET = 400000  # at most about this many vertices: coarser beyond (a warning's
                              # worth: the per-pixel material, bridge.zebra_shader, is exact)


def zebra_resolutions(surfaces: Sequence[Surface], light: ZebraLight,
                      pixels_per_unit: float) -> list[tuple[int, int] | int]:
    """Samples per knot span (ru, rv) of each B-spline surface (steps per edge of a triangular
    patch) for vertex-coloured zebra stripes whose edges step at most ZEBRA_STEP_PX pixels at
    `pixels_per_unit` pixels per model unit.

    Linear interpolation across an edge of parameter length h of f = 1/2 + 1/2 cos(psi), psi
    = k phi, errs by at most h^2 |f''| / 8 (the interpolation remainder), with f'' <= psi'^2 / 2
    (psi's own curvature neglected); where the stripe edge lies (f = 1/2, |f'| = |psi'| / 2)
    that moves it by h^2 |psi'| / 4 along the edge, i.e. (pixels) l * Delta / 4 with l = s |S_u|
    h the edge's length on the picture and Delta = k |phi_u| h its phase step. Summed over
    the two directions of a triangle and asked to stay below the step: each direction's
    s |S_u| k |phi_u| h^2 <= 2 * ZEBRA_STEP_PX, with phi_u exact
    (reflection_angle_derivatives) at ZEBRA_ESTIMATE_SAMPLES per span, the largest per span
    deciding. Where the whole exceeds ZEBRA_VERTEX_BUDGET all are scaled down alike."""
    if not (np.isfinite(pixels_per_unit) and pixels_per_unit > 0):
        raise InputError(f"zebra mesh: pixels per unit must be positive, got {pixels_per_unit!r}")
    needs = [_zebra_need(s, light, pixels_per_unit) for s in surfaces]
    counts = [(ru * spans_u + 1) * (rv * spans_v + 1) for (ru, rv), (spans_u, spans_v) in needs]
    shrink = min(1.0, np.sqrt(ZEBRA_VERTEX_BUDGET / max(sum(counts), 1)))
    out = []
    for surface, ((ru, rv), _) in zip(surfaces, needs):
        ru, rv = (max(1, int(np.floor(r * shrink))) for r in (ru, rv))
        out.append(max(ru, rv) if surface.kind == "triangular_bezier" else (ru, rv))
    return out


def _zebra_need(surface, light, pixels_per_unit):
    """((ru, rv) samples per span, (spans_u, spans_v)) of zebra_resolutions, unbudgeted."""
    if surface.kind == "triangular_bezier":
        i, j, _ = tessellate.barycentric_grid(ZEBRA_ESTIMATE_SAMPLES)
        u, v = i / ZEBRA_ESTIMATE_SAMPLES, j / ZEBRA_ESTIMATE_SAMPLES
        widths, spans = (np.ones(len(u)), np.ones(len(u))), (1, 1)
    else:
        lines = [tessellate.sample_parameters(k, p, ZEBRA_ESTIMATE_SAMPLES)
                 for k, p in zip(surface.knots, surface.degree)]
        # each sample's knot span width (its cell's step times the samples per span; the
        # domain's end: the last span's)
        steps = [np.diff(params) * ZEBRA_ESTIMATE_SAMPLES for params, _, _ in lines]
        spans_of = [np.append(step, step[-1]) for step in steps]
        u, v = (g.ravel() for g in np.meshgrid(lines[0][0], lines[1][0], indexing="ij"))
        widths = tuple(g.ravel() for g in np.meshgrid(*spans_of, indexing="ij"))
        spans = (lines[0][2], lines[1][2])
    ders = surface.derivatives(u, v, 2)
    with np.errstate(divide="ignore", invalid="ignore"):  # singular points: masked below
        _, phi_u, phi_v = reflection_angle_derivatives(ders, light.view, light.axis)
    regular = ~singular_parameters(ders)
    need = []
    for rate, tangent, width in ((phi_u, ders[1, 0], widths[0]), (phi_v, ders[0, 1], widths[1])):
        # h^2 s |S_x| k |phi_x| <= 2 step  ->  samples per span = width / h
        speed = pixels_per_unit * np.linalg.norm(tangent, axis=-1) * light.stripes * np.abs(rate)
        samples = width * np.sqrt(np.where(regular, speed, 0.0) / (2.0 * ZEBRA_STEP_PX))
        finite = samples[np.isfinite(samples)]
        need.append(max(1, int(np.ceil(finite.max(initial=1.0)))))
    return tuple(need), spans


def zebra_mesh(entities: Iterable[Entity], light: ZebraLight,
               framed: Iterable[Entity] | None = None) -> Inspection:
    """The inspection mesh of `entities` for vertex-coloured zebra stripes of `light`
    (zebra_resolutions) at ZEBRA_PIXELS_PER_DIAGONAL pixels over the bounding-box diagonal of
    the surfaces a picture frames with them: `framed` (default: these)."""
    surfaces = _inspected(entities)
    diagonal = bounding_box_diagonal(*(surfaces if framed is None else surfaces_of(framed)))
    pixels_per_unit = ZEBRA_PIXELS_PER_DIAGONAL / (diagonal or 1.0)
    return _tessellated(surfaces, zebra_resolutions(surfaces, light, pixels_per_unit))


def inspect(diagnostic: str, inspection: Inspection, distance: float = 1.0,
            bases: Mapping[str, Entity] | None = None, pull: ArrayLike = (0.0, 0.0, 1.0),
            view: ArrayLike = (0.0, 1.0, 0.0), axis: ArrayLike | None = None,
            stripes: int = ZEBRA_STRIPES,
            up: ArrayLike | None = None,
            progress: Callable[[float, str], None] | None = None) -> dict[str, Values]:
    """{attribute: (V,) values} of one diagnostic on the inspection mesh, plus `oi_degenerate`
    and `oi_trimmed` (outside a triangular patch's trim: values extrapolated, see `counted`).

    ZEBRA: light lines along `axis`, by default picture_plane_direction(view, up=up)
    (zebra_light).
    progress(fraction, message): called before each entity (fraction of the entities done).

    bases: {name: entity} the offset results' sources (OFFSET_ERROR: the result's meta
    "source" names its base; the distance is the result's meta "distance" when it has one;
    it also writes oi_cusp, the base's d * kappa at each point's base parameter: >= 1 where
    the offset result folds)."""
    diagnostic = diagnostic_name(diagnostic)
    if not np.isfinite(distance):
        raise InputError(f"distance must be a finite length, got {distance!r}")
    count = len(inspection.mesh.vertices)
    out = {name: np.zeros(count) for name in ATTRIBUTES[diagnostic]}
    degenerate = np.zeros(count, dtype=bool)
    if diagnostic in ("CREASE", "GAP"):
        parts = list(inspection.parts())
        joins = join_measures([p[0] for p in parts], [p[2] for p in parts], bases)
        for (_, where, _), (gap, crease, _) in zip(parts, joins):
            out.setdefault("oi_gap", np.zeros(count))[where] = gap
            out.setdefault("oi_crease_deg", np.zeros(count))[where] = crease
    if diagnostic == "ZEBRA":
        light = zebra_light(view, axis, stripes, up)
        view, axis = light.view, light.axis
    for index, (entity, where, uv) in enumerate(inspection.parts()):
        if progress is not None:
            progress(index / len(inspection.entities), entity.name)
        ev = evaluate(entity, uv[:, 0], uv[:, 1])
        degenerate[where] = ev.degenerate
        if diagnostic in ("CURVATURE", "CUSP"):
            k, h, kmin, kmax = curvature(ev)
            if diagnostic == "CURVATURE":
                for name, values in zip(ATTRIBUTES["CURVATURE"], (k, h, kmin, kmax)):
                    out[name][where] = values
            else:
                out["oi_cusp"][where] = cusp_indicator(kmin, kmax, distance)
                out["oi_kmin"][where], out["oi_kmax"][where] = kmin, kmax
        elif diagnostic == "OFFSET_ERROR":
            base = base_of(entity, bases or {})
            d = float(entity.meta.get("distance", distance))
            out["oi_offset_error"][where], out["oi_cusp"][where] = offset_measures(
                entity, base, uv[:, 0], uv[:, 1], d)
        elif diagnostic == "ZEBRA":
            out["oi_zebra"][where] = zebra(ev.normals, view, axis, stripes)
        elif diagnostic == "DRAFT":
            out["oi_draft_deg"][where] = draft_angle(ev.normals, pull)
    out["oi_degenerate"] = degenerate
    out["oi_trimmed"] = ~inspection.mesh.inside
    return out


def counted(values: Mapping[str, Values]) -> Mask | slice:
    """The vertices whose values count for ranges and figures: not outside a trim (a trimmed
    patch's mesh keeps the triangles reaching into its trim, their outer corners extrapolate)."""
    trimmed = values.get("oi_trimmed")  # None (not painted, an older mesh): every vertex
    return slice(None) if trimmed is None else ~np.asarray(trimmed, bool)


def split(inspection: Inspection, values: Mapping[str, Values]) -> list[dict[str, Values]]:
    """Per entity of the inspection: {attribute: its vertices' values} (vertex order of the
    entity's own tessellation: merge keeps each part's vertices together, in order)."""
    return [{name: v[where] for name, v in values.items()}
            for where in inspection.vertex_groups()]


def base_of(result: Entity, bases: Mapping[str, Entity]) -> Entity:
    """The base surface an offset result was made from (its meta 'source'), or InputError.
    An offset result says which method made it (meta 'method')."""
    if "method" not in result.meta:
        raise InputError(f"{result.name}: not an offset result: offset error needs the surface"
                         " it was offset from (select offset results)")
    names = source_names(result)
    for name in names:
        if name in bases and bases[name] is not result:
            return bases[name]
    raise InputError(f"{result.name}: offset error needs the surface it was offset from "
                     f"(meta source {names!r} not found)")


def marked_area(vertices: Points, triangles: Indices, marked: Mask,
                inside: Mask | None = None) -> tuple[float, float]:
    """(marked area, total area) of a triangle mesh with a mask per vertex: each triangle
    weighted by the fraction of its corners marked, and (inside: a per-vertex trim mask) by
    the fraction inside the trim."""
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=-1)
    if inside is not None:
        area = area * np.mean(np.asarray(inside, bool)[triangles], axis=1)
    share = np.mean(np.asarray(marked, bool)[triangles], axis=1)
    return float(np.sum(area * share)), float(np.sum(area))


def folded_area(vertices: Points, triangles: Indices, cusp: Values,
                inside: Mask | None = None) -> tuple[float, float]:
    """(area where the offset folds, total area): marked_area of the vertices with a cusp
    indicator d * kappa >= 1 (folded)."""
    return marked_area(vertices, triangles, np.asarray(cusp) >= 1.0, inside)


def triangles_of(mesh: tessellate.Tessellation) -> Indices:
    """The mesh's faces as triangles (quads split in two)."""
    faces = mesh.faces
    return faces if faces.shape[1] == 3 else tessellate.quads_to_triangles(faces, mesh.patch)[0]


def cusp_area(inspection: Inspection, cusp: Values) -> tuple[float, float]:
    """folded_area of an inspection mesh (quads split in two triangles), inside its trims."""
    return folded_area(inspection.mesh.vertices, triangles_of(inspection.mesh), cusp,
                       inspection.mesh.inside)
