"""The offset of one patch by Algorithms 2-3 on each sub-patch of Algorithm 1: the covers tried
in turn with their checks, the sub-triangles extended to a nearby parabolic line (Case 2) or
split in four when no cover holds, the singular-point search.
Paper: Bastl et al., Algorithms 1-3 on Algorithm 1's sub-patches. Notes: docs/methods/bastl.md.
"""
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from ...splines.differential import cross
from ...splines.triangular import QUARTERS
from ...splines.types import Array
from .bernstein import IDENTITY_TRIANGLE, _fixed_values, _lattice, evaluate_bernstein, trim_values
from .power_form import (_restricted, d_matrices, parabolic_lines, parabolic_polynomial,
                         power_coefficients)
from .subdivision import LINE_TOLERANCE, _line_values, lines_in_triangle
from .normals import _normal_polynomial, _unit
from .cover import (Cover, _angle_cover, _area, _boundary_normals, _triangle_cover,
                    cover_coordinates, sphere_numerators)
from .cones import _sound_cone_trims, base_trims, cone_trim, normal_cones, trim_slack
from .convolution import BaseMap, _trimmed_pieces, convolution
from .pieces import (Construction, _make_pieces, _orientation, _signed_homogeneous,
                     _swap_st, domain_triangle)

MAX_SPLITS = 4              # patch subdivisions when the Gauss image is too large
SINGULAR_LATTICE = 40      # lattice of the search for a singular point (_singular_point)
SINGULAR_COARSE = 8         # the coarse lattice its bound is tried on first
POLE_EDGE_RATIO = 1e-6      # smallest |Q| on an angle cover's pole edge, relative to its max
THIN_ASPECT = 1e-2          # a sub-triangle thinner than this: base-point trims, no cones
NEEDLE_ASPECT = 1e-4        # a sub-triangle thinner than this (_aspect) is not split
BALANCE_FROM = 4.0          # angle vertices this far: balanced rays first (_rescaled)
EXTENSION_AREA = 4.0        # largest area ratio of a triangle extended to a parabolic line
EXTENSION_STRETCH = (8.0, 3.0)  # heights of a triangle stretched from its parabolic edge


class _Convolved(NamedTuple):
    """A cover that passed its checks, with its cone trims (39) and convolution (37) X / W of
    that degree and base map (36): what _covers makes a Construction of."""
    cover: Cover
    trims: list
    x: Array
    w: Array
    degree: int
    base: BaseMap


def _singular_point(a):
    """A point of the closed domain where a_u x a_v = 0 (Gauss-Newton on n(u, v) = 0 from the
    lattice points of smallest |n|, all at once), or None."""
    normal = _normal_polynomial(a)
    # no zero anywhere when |n| stays above 1e-9 scale between the lattice points: every point
    # of the triangle is within 0.75 / L of a centroid of the lattice of L steps (sqrt(5)/3 of
    # a cell's leg), and |n(p) - n(q)| <= max ||J||_F |p - q|, the Jacobian J = (n_u, n_v)
    # being affine in (u, v) (its Frobenius norm convex: largest at a corner). Tried first on
    # a coarse lattice (SINGULAR_COARSE), against the largest scale the fine one can have
    # (the coarse maximum plus that bound), so that it says None only where the fine test
    # and the search would
    corners = IDENTITY_TRIANGLE
    lipschitz = np.sqrt(np.max(np.sum(_normal_derivatives(a, corners[:, 0], corners[:, 1]) ** 2,
                                      axis=(0, 2))))
    s, t = _lattice(SINGULAR_COARSE)
    coarse = np.linalg.norm(normal(s, t), axis=1)
    reach = lipschitz * 0.75 / SINGULAR_COARSE
    if coarse.min() - reach > 1e-9 * (coarse.max() + reach):
        return None
    s, t = _lattice(SINGULAR_LATTICE)
    s, t = np.concatenate([s, [0, 1, 0]]), np.concatenate([t, [0, 0, 1]])
    values = np.linalg.norm(normal(s, t), axis=1)
    scale = values.max()
    if values.min() - lipschitz * 0.75 / SINGULAR_LATTICE > 1e-9 * scale:
        return None
    start = np.argsort(values)[:4]
    u, v = s[start], t[start]
    for _ in range(30):
        au = 2 * a["20"] * u[:, None] + a["11"] * v[:, None] + a["10"]
        av = a["11"] * u[:, None] + 2 * a["02"] * v[:, None] + a["01"]
        n = cross(au, av)
        nu, nv = _normal_derivatives(a, u, v)
        jtj = np.array([[np.sum(nu * nu, 1), np.sum(nu * nv, 1)],
                        [np.sum(nu * nv, 1), np.sum(nv * nv, 1)]]).transpose(2, 0, 1)
        jtr = -np.column_stack([np.sum(nu * n, 1), np.sum(nv * n, 1)])
        step = (np.linalg.pinv(jtj) @ jtr[..., None])[..., 0]  # singular J^T J: least norm
        u = np.clip(u + step[:, 0], 0, 1)
        v = np.clip(v + step[:, 1], 0, 1 - u)
    left = np.linalg.norm(normal(u, v), axis=1)
    best = np.argmin(left)
    return np.array([u[best], v[best]]) if left[best] < 1e-9 * scale else None


def _normal_derivatives(a, u, v):
    """d n / du, d n / dv of n = a_u x a_v (Eq. 5) at the points (u, v): shape (2, N, 3)."""
    u, v = np.asarray(u, float)[:, None], np.asarray(v, float)[:, None]
    au = 2 * a["20"] * u + a["11"] * v + a["10"]
    av = a["11"] * u + 2 * a["02"] * v + a["01"]
    return np.array([cross(2 * a["20"], av) + cross(au, a["11"]),
                     cross(a["11"], av) + cross(au, 2 * a["02"])])


def _contact(a, lines):
    """Where the closed domain meets parabolic lines: None, or {'points': (n, 2), 'edge': bool}
    (a whole edge on a line: the Gauss image is a biangle; a vertex only: a cusp). More than
    one line touching -> 'split'."""
    touched = [n for n, line in enumerate(lines)
               if np.min(np.abs(_line_values(line, IDENTITY_TRIANGLE))) < LINE_TOLERANCE * 10]
    if not touched:
        return None
    if len(touched) > 1:
        return "split"
    line = lines[touched[0]]
    on = np.abs(_line_values(line, IDENTITY_TRIANGLE)) < LINE_TOLERANCE * 10
    corners = IDENTITY_TRIANGLE[on]
    if len(corners) >= 2:
        p = np.linspace(0, 1, 17)[:, None]
        return {"points": corners[0] + p * (corners[1] - corners[0]), "edge": True}
    return {"points": corners, "edge": False}


def _split4(patch):
    return [(_restricted(patch, tri), tri) for tri in QUARTERS]


def _offset_subpatch(sub, distance, depth=0, lines=None, cone_trims=True):
    """Algorithms 2 and 3 for one sub-patch without interior parabolic points: list of
    Constructions, or of ('left out', sub-patch[, 'needle']) for parts left out. The cover is the
    angle at a touching parabolic line's normal (an edge on it: biangle; a corner: cusp) or the
    circumscribed triangle; each candidate is checked on samples of the sub-patch (its normals
    must land inside the cover and the trim, and map back to their own (u, v)). When none
    gives pieces with positive weights all over the trim, a parabolic line close by (or at a
    corner) is used: the sub-patch is offset as part of the larger patch over a triangle with
    an edge on that line (_extended_triangle; Case 2 of Algorithm 2 applies to it, and the
    factor (1 - s - t) of (36) divides out, Example 2), trimmed to the sub-patch by the
    base-point trims (base_trims). Then an angle cover whose Q is regular on the pole edge
    only relative to that edge (_pole_edge_regular), then the sub-patch is split in four (up
    to MAX_SPLITS times). `lines`: the parabolic lines in the sub-patch's coordinates, carried
    from the patch Algorithm 1 cut (lines_in_triangle); recomputed from the sub-patch when not
    given.
    cone_trims: as _covers."""
    a = power_coefficients(sub)
    if lines is None:
        lines = parabolic_lines(parabolic_polynomial(a))
    deferred = []
    valid = _covers(sub, lines, distance, deferred=deferred, cone_trims=cone_trims)
    if valid and valid[-1].complete:
        return valid[-1:]
    for extended in (_extended_triangles(lines) if depth <= 1 else []):
        big = _restricted(sub, extended, name=f"{sub.name}/extended")
        more = _covers(big, lines_in_triangle(lines, extended), distance, extended,
                      cone_trims=cone_trims)
        if more and more[-1].complete:
            return more[-1:]
        valid += more
    # an angle cover regular on its pole edge relative to the edge (a thin sub-triangle along
    # a parabolic line, _pole_edge_regular) before splitting or leaving parts out
    for deferred_entry in deferred:
        entry = deferred_entry()
        if entry.complete:
            return [entry]
    if valid and depth >= MAX_SPLITS:
        return [min(valid, key=lambda v: sum(_area(x) for x in v.lost))]
    if depth >= MAX_SPLITS:  # nearly developable next to a parabolic line: left out, flagged
        return [("left out", sub)]
    if not valid and _aspect(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE)) < NEEDLE_ASPECT:
        # no cover passes its checks on a needle: its quarters are needles of its shape, whose
        # reparameterisation (36) is as ill-conditioned (Blender's torus, triangle 21: a
        # needle of width 5e-6 along a parabolic line, whose 256 quarters at depth 4 all
        # failed in 7 s): left out at once, flagged
        return [("left out", sub, "needle")]
    return [piece for part, triangle in _split4(sub) for piece in
            _offset_subpatch(part, distance, depth + 1, lines_in_triangle(lines, triangle),
                             cone_trims)]


def _aspect(triangle):
    """2 area / (longest edge)^2 of a triangle ((3, 2) vertices): its width over its length,
    sqrt(3) / 2 for an equilateral one, 0 for a degenerate one."""
    triangle = np.asarray(triangle, float)
    longest = max(np.sum((triangle[a] - triangle[b]) ** 2) for a, b in ((0, 1), (1, 2), (2, 0)))
    return 2 * _area(triangle) / longest if longest > 0 else 0.0


def _pole_edge_regular(cover, base, samples=33, relative_to="cover"):
    """For an angle cover: Q = b^T D b / (1 - s - t) (36, the factor divided out) keeps away
    from 0 on the edge s + t = 1 (the pole, the parabolic line's normal): there the base map
    runs along the parabolic line, and where Q vanishes too (the parabolic conic singular at
    the pole, Remark 9) the piece's denominator Q^2 w_b vanishes on the edge and its base
    points run off. Relative to Q's size on the cover; always True for a triangle cover.

    relative_to="edge": one sign on the edge and |Q| above POLE_EDGE_RATIO of its largest
    value on the edge itself. The homogeneous Q grows like |xi_h|^4 towards the angle's
    vertex, far out in the plane (33) when the Gauss image is small and close to the pole, so
    on a thin sub-triangle along a parabolic line Q on the edge can be 4e-8 of Q at the vertex
    without vanishing anywhere (Blender's torus, triangles 11, 21, 27, 37, 59: Algorithm 1's
    strips between a parabolic line and the edge u + v = 1): such covers are regular, and
    _offset_subpatch takes them before splitting the sub-patch (where the criterion relative
    to the cover made it split MAX_SPLITS times and leave parts out)."""
    if cover.kind != "angle":
        return True
    q, k = base.w, base.degree
    edge = _fixed_values(q, k, "edge", samples - 1)
    if relative_to == "edge":
        return bool((np.all(edge > 0) or np.all(edge < 0))
                    and np.abs(edge).min() > POLE_EDGE_RATIO * np.abs(edge).max())
    return bool(np.abs(edge).min()
                > POLE_EDGE_RATIO * np.abs(_fixed_values(q, k, "lattice", 12)).max())


def _extended_triangles(lines):
    """Triangles T' containing the domain triangle, with one edge on a parabolic line that
    does not cross the domain and no line crossing T' (in the sub-patch's (u, v), CCW like
    the domain), to offset the sub-patch as a part of the patch over T' (Case 2 of
    Algorithm 2). A line close by or through a corner: the two edges from the vertex
    farthest from the line prolonged to it (the smallest such T' of at most EXTENSION_AREA
    times the domain's area). An edge on a line: the opposite vertex moved away from the line
    along the median, the triangle EXTENSION_STRETCH times higher (a tiny triangle cut off at
    a corner by Algorithm 1 has a tiny Gauss image next to the parabolic normal, where
    b^T D b is too small to certify positive weights; a larger one's is well apart)."""
    out = []
    for line in lines:
        values = _line_values(line, IDENTITY_TRIANGLE)
        if values.max() > LINE_TOLERANCE and values.min() < -LINE_TOLERANCE:
            continue
        values = values * np.sign(values[np.argmax(np.abs(values))])
        on = values < LINE_TOLERANCE * 10
        if on.sum() != 2:
            continue
        apex = int(np.argmax(values))
        middle = IDENTITY_TRIANGLE[on].mean(axis=0)
        for stretch in EXTENSION_STRETCH:
            triangle = IDENTITY_TRIANGLE.copy()
            triangle[apex] = middle + stretch * (IDENTITY_TRIANGLE[apex] - middle)
            if not any(_line_values(other, triangle).max() > LINE_TOLERANCE
                       and _line_values(other, triangle).min() < -LINE_TOLERANCE
                       for other in lines):
                out.append(triangle)
    best = _prolonged_triangle(lines)
    return ([best] if best is not None else []) + out


def _prolonged_triangle(lines):
    best = None
    for line in lines:
        values = _line_values(line, IDENTITY_TRIANGLE)
        if values.max() > LINE_TOLERANCE and values.min() < -LINE_TOLERANCE:
            continue
        values = values * np.sign(values[np.argmax(np.abs(values))])
        apex = int(np.argmax(values))
        if np.sum(values < LINE_TOLERANCE * 10) >= 2:
            continue                                   # an edge on it already
        corners = [IDENTITY_TRIANGLE[apex]]
        area = 1.0
        others = ((apex + 1) % 3, (apex + 2) % 3)
        if min(values[apex] - values[j] for j in others) <= LINE_TOLERANCE:
            continue                                   # an edge parallel to the line
        for j in others:
            scale = values[apex] / (values[apex] - values[j])
            corners.append(IDENTITY_TRIANGLE[apex] + scale * (IDENTITY_TRIANGLE[j]
                                                              - IDENTITY_TRIANGLE[apex]))
            area *= scale
        triangle = np.array(corners)
        if area > EXTENSION_AREA:
            continue
        crossing = any(_line_values(other, triangle).max() > LINE_TOLERANCE
                       and _line_values(other, triangle).min() < -LINE_TOLERANCE
                       for other in lines)
        if not crossing and (best is None or area < best[0]):
            best = (area, triangle)
    return None if best is None else best[1]


def _covers(sub, lines, distance, extended=None, deferred=None, cone_trims=True):
    """The covers of Algorithm 2 tried on `sub` (the angle at a touching parabolic line, the
    circumscribed triangle), each with its convolution and trims (Algorithm 3) and its pieces
    made positive; the list ends early at the first that loses no part. extended: the
    triangle (in the original sub-patch's (u, v)) that `sub` extends the original over; the
    trims then keep the base points inside the original (base_trims). deferred: a list that
    receives, for each angle cover whose Q is regular on the pole edge only relative to the
    edge (_pole_edge_regular), a function giving its entry. cone_trims=False: all four exact
    base-point trims (base_trims) and no cone trims (39), whose plane or quadric is fitted to
    the edge's normals (exact_poles: edges through a singular corner, where |a_u x a_v| is
    small, leave the fit 1e-12 off it)."""
    a = power_coefficients(sub)
    contact = _contact(a, lines)
    normal = _normal_polynomial(a)
    attempts = []
    if isinstance(contact, dict):
        # the angle with its rays scaled to its vertex's distance (_balanced_angle): Blender's
        # torus at 16 x 20, triangles 3, 29, 541 ...: 6-17 positive-weight pieces, a piece
        # without area or 26 of 861 offset points left uncovered with unit rays; 3 pieces,
        # exact and covering, balanced
        angle = _angle_cover(normal, a, contact, d_matrices(a)[0])
        if angle is not None and _rescaled(angle):
            attempts.append(lambda: _balanced_angle(angle))
        attempts.append(lambda: angle)
    if contact is None or (isinstance(contact, dict) and not contact["edge"]):
        attempts.append(lambda: _triangle_cover(normal, _unit(normal(1 / 3, 1 / 3))))
    if contact == "split":
        return []
    cones = normal_cones(a)
    gauss = "biangle" if isinstance(contact, dict) and contact["edge"] else "triangle"
    slack = trim_slack(sub, extended)
    # a thin sub-triangle's cones (38) are fitted to nearly collinear edge normals and dip
    # 2e-9 below 0 on their own edge between samples (Blender's torus at 16 x 20, triangle
    # 348: a strip of width 5e-5 along a parabolic line): the exact base-point trims instead
    # the same for a tiny one (its edge normals nearly one: Blender's torus at 16 x 20,
    # triangle 738: a corner cut off at 1e-4 by a parabolic line, |xi| = 5e4)
    own = np.asarray(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE), float)
    if _aspect(own) < THIN_ASPECT or np.ptp(own, axis=0).max() < THIN_ASPECT:
        cone_trims = False

    def entry(cover, trims, x, w, degree, base):
        # the cone trims of every cone (when made: cone_trims), the cover ratio's region
        every_cone = list(trims) if cone_trims else []
        sound = _sound_cone_trims(sub, cover, trims)
        trims = sound + base_trims(a, cover, base, sound, extended=extended,
                                   every=len(sound) < len(trims) or not cone_trims
                                   or _rescaled(cover),
                                   slack=slack)
        homogeneous = _signed_homogeneous(sub, cover, x, w, degree)
        if _orientation(sub, cover, homogeneous, degree) < 0:
            cover, homogeneous, both, base = _swap_st(cover, homogeneous, degree,
                                                      trims + every_cone, base)
            trims, every_cone = both[:len(trims)], both[len(trims):]
        kept, lost = _trimmed_pieces(homogeneous, degree, trims, base,
                                     lambda: _outline(normal, cover))
        return Construction(cover, gauss, degree, kept, lost, cones, domain_triangle(sub),
                            every_cone if cone_trims else None)

    def construction(cover):
        """Trims (39) and convolution (37) of a cover, or None if it fails the checks."""
        bn, _ = sphere_numerators(cover)
        trims = [cone_trim(cone, bn, cover.kind == "angle") for cone in cones
                 if cone is not None and cone_trims]
        x, w, degree, base = convolution(a, cover, distance)
        if _rescaled(cover) and not _convolution_holds(a, cover, x, w, degree, base,
                                                       distance):
            return None
        made = _Convolved(cover, trims, x, w, degree, base)
        return made if _cover_checks(sub, cover, trims, base) else None

    def edge_regular_entry(made):
        """The entry of an angle cover regular on its pole edge only relative to the edge:
        made with the angle's rays scaled to the vertex's distance first (_balanced_angle),
        the same region of the sphere with its homogeneous coordinates of one size."""
        balanced = construction(_balanced_angle(made.cover))
        if balanced is not None and _pole_edge_regular(balanced.cover, balanced.base):
            result = entry(*balanced)
            if result.complete:
                return result
        return entry(*made)

    valid = []
    for attempt in attempts:
        cover = attempt()
        if cover is None:
            continue
        made = construction(cover)
        if made is None:
            continue
        if not _pole_edge_regular(cover, made.base):
            if deferred is not None and _pole_edge_regular(cover, made.base, relative_to="edge"):
                deferred.append(lambda made=made: edge_regular_entry(made))
            continue
        valid.append(entry(*made))
        if valid[-1].complete:
            break
    return valid


def _rescaled(cover):
    """An angle cover whose rays _balanced_angle scales (its vertex beyond BALANCE_FROM):
    base_trims' lattice of samples lands elsewhere on it, and on Blender's sphere's pole triangle
    (SPHERE_3) missed where the cone trims let base points at u = -0.63 through; such covers
    keep all base-point trims."""
    return cover.kind == "angle" and float(np.linalg.norm(cover.vertices[2])) > BALANCE_FROM


def _convolution_holds(a, cover, x, w, degree, base, distance, steps=6):
    """Whether the convolution's numerators X / W (37) are a(u_b, v_b) + d b at interior
    lattice points of the cover, 1e-9 of the patch's size: with balanced rays (_balanced_angle)
    they were 4e-6 off on Blender's torus (4 x 4, triangle 10, vertex at 27: coefficients of
    size |v|^8 cancelling), and such a cover is not taken (its unit-ray one is tried next)."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = (i > 0) & (j > 0) & (i + j < steps)
    s, t = i[keep] / steps, j[keep] / steps
    bn, wb = sphere_numerators(cover)
    with np.errstate(all="ignore"):
        u, v = base.parameters(s, t)
        b = evaluate_bernstein(bn, 2, s, t) / evaluate_bernstein(wb, 2, s, t)[:, None]
        point = (np.outer(u * u, a["20"]) + np.outer(u * v, a["11"]) + np.outer(v * v, a["02"])
                 + np.outer(u, a["10"]) + np.outer(v, a["01"]) + a["00"] + distance * b)
        made = evaluate_bernstein(x, degree, s, t) / evaluate_bernstein(w, degree, s, t)[:, None]
    size = sum(float(np.linalg.norm(a[key])) for key in a) + abs(distance)
    error = np.linalg.norm(made - point, axis=1)
    return bool(np.all(np.isfinite(error)) and np.all(error < 1e-9 * size))


def _outline(normal, cover):
    """(s, t) in the cover of the sub-patch's boundary normals (BOUNDARY_SAMPLES per edge),
    those finite and inside the (s, t) triangle (an angle's pole edge is left out)."""
    with np.errstate(all="ignore"):
        s, t = cover_coordinates(cover, _boundary_normals(normal)[0])
    keep = (np.isfinite(s) & np.isfinite(t) & (s >= 0) & (t >= 0) & (s + t <= 1))
    return np.column_stack([s[keep], t[keep]])


def _balanced_angle(cover):
    """The angle cover with its rays e1, e2 scaled to the length |v| of its vertex v:
    xi = v + (s |v| e1 + t |v| e2) / w covers the same angle (a projective reparameterisation
    of the (s, t) triangle), but its homogeneous xi_h = s |v| e1 + t |v| e2 + w v and weight
    omega^2 + |xi_h|^2 (35) keep one order of size from the pole edge (w = 0) to the vertex
    (w = 1), where with unit rays they grow like |v|^2 (|v| is large when the Gauss image is
    small and near the pole): b^T D b and the offset's denominator (37) then span some 20
    orders of magnitude and their signs are no longer certified by their coefficients."""
    if cover is None:
        return None
    e1, e2, vertex = cover.vertices
    e1, e2 = e1 / np.linalg.norm(e1), e2 / np.linalg.norm(e2)     # idempotent
    scale = max(float(np.linalg.norm(vertex)), 1.0)
    return replace(cover, vertices=np.array([scale * e1, scale * e2, vertex]))


def _cover_checks(sub, cover, trims, base, steps=12):
    """The sub-patch's normals at interior lattice points lie in the cover's triangle and
    inside the trim, and the reparameterisation (36) takes them back to their (u, v)."""
    i, j = np.indices((steps + 1, steps + 1))
    keep = (i > 0) & (j > 0) & (i + j < steps)
    u, v = i[keep] / steps, j[keep] / steps
    normals = _unit(_normal_polynomial(power_coefficients(sub))(u, v))
    with np.errstate(all="ignore"):
        s, t = cover_coordinates(cover, normals)
        if not np.all(np.isfinite(s) & np.isfinite(t)):
            return False
        if np.any((s < 0) | (t < 0) | (s + t > 1)):
            return False
        if any(np.any(values < 0) for values in trim_values(trims, s, t)):
            return False
        ub, vb = base.parameters(s, t)
    # the round trip within 1e-6 of the input patch's (u, v) and 1e-3 of the sub-patch's own:
    # near a parabolic line (36) inverts a Gauss map whose derivative is nearly singular
    # across the line, and on a strip 1e-4 wide along it (Blender's torus at 16 x 20,
    # triangle 611) its rounding reaches 2e-6 of the strip's own width (2e-10 of the patch),
    # which an absolute 1e-6 there rejected, splitting the strip into 30 flagged pieces
    tri = np.asarray(sub.meta.get("domain_triangle", IDENTITY_TRIANGLE), float)
    jac = np.column_stack([tri[0] - tri[2], tri[1] - tri[2]])
    local = np.vstack([ub - u, vb - v])
    return bool(np.all(np.abs(local) < 1e-3) and np.all(np.abs(jac @ local) < 1e-6))


def _subpatch_pieces(base, triangles, lines, source, cone_trims=True):
    """Algorithms 2-3 (_offset_subpatch) for the sub-patches of `base` over `triangles`
    (Algorithm 1's, in its (u, v)), numbered from source.subpatch: the pieces, the parts left
    out and the needles left out (NEEDLE_ASPECT). cone_trims: as _covers."""
    subs = [base] if len(triangles) == 1 and np.array_equal(
        triangles[0], IDENTITY_TRIANGLE) else [_restricted(base, tri) for tri in triangles]
    pieces, left_out, needles = [], [], []
    for sub_number, (sub, triangle) in enumerate(zip(subs, triangles), start=source.subpatch):
        for result in _offset_subpatch(sub, source.distance,
                                       lines=lines_in_triangle(lines, triangle),
                                       cone_trims=cone_trims):
            if not isinstance(result, Construction):          # ('left out', sub[, 'needle'])
                (needles if result[2:] == ("needle",) else left_out).append(result[1])
                continue
            pieces += _make_pieces(result, source.numbered(sub_number))
    return pieces, left_out, needles
