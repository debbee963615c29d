"""Trimmed tessellation (issue 12): tessellate_surface on a surface with `trims` keeps only the
trimmed region, cut along the trim curves (trimmed_mesh): the faces' (u, v) areas add up to
the area of the loops' polygons, every face lies inside them, winds counter-clockwise, no
sliver is left, vertices on the cut are points of the trim curves, holes stay open; on the
impeller of pyiges, on random star-shaped loops with holes, on a .3dm cap with a hole written
by rhino3dm; untrimmed surfaces give the mesh they always did."""
import pathlib

import numpy as np
import pytest
from hypothesis import assume, given, strategies as st

from offset_inspector.core.formats import trims
from offset_inspector.core.inspection import tessellate as tess, trimmed_mesh as tm
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface

from ...support import planar_cross
from .test_tessellate import random_surface

SLIVER = 1e-10  # no triangle's (u, v) area is below this fraction of its grid cell's (the
# impeller's smallest: 3.5e-9, a fan along a nearly straight trim curve)


def uv_areas(mesh):
    t = mesh.uv[mesh.faces]
    return planar_cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) / 2


def refined(surface, resolution):
    """The loops' polygons as the clipping uses them (trimmed_mesh.trim_polygons)."""
    (p, q), (ku, kv) = surface.degree, surface.knots
    us = tess.sample_parameters(ku, p, resolution)[0]
    vs = tess.sample_parameters(kv, q, resolution)[0]
    return tm.trim_polygons(surface, us, vs)


def loop_areas(points, loop):
    return np.array([trims.signed_area_of(points[loop == k]) for k in np.unique(loop)])


def check_trimmed(surface, resolution=4):
    """The properties every trimmed mesh has; returns (mesh, polygon area, points, loop)."""
    mesh = tess.tessellate_surface(surface, resolution, triangles=True)
    points, curve, t, exact, loop, (us, vs) = refined(surface, resolution)
    area = loop_areas(points, loop).sum()
    a = uv_areas(mesh)
    assert mesh.faces.shape[1] == 3 and len(mesh.faces) > 0
    # covering: the faces' areas add up to the polygons' (outer minus holes)
    assert a.sum() == pytest.approx(area, rel=1e-11, abs=0)
    # counter-clockwise, and no slivers: every face above SLIVER of its grid cell's area
    centroid = mesh.uv[mesh.faces].mean(axis=1)
    i = np.clip(np.searchsorted(us, centroid[:, 0]) - 1, 0, len(us) - 2)
    j = np.clip(np.searchsorted(vs, centroid[:, 1]) - 1, 0, len(vs) - 2)
    assert np.all(a > SLIVER * np.diff(us)[i] * np.diff(vs)[j])
    # inside: every face's centroid inside the loops (even-odd over the polygons' edges)
    nxt = np.arange(1, len(points) + 1)
    for k in np.unique(loop):
        idx = np.flatnonzero(loop == k)
        nxt[idx[-1]] = idx[0]
    assert tm.inside_loops(centroid, points, points[nxt]).all()
    # exact vertices and normals, as tessellate_surface's untrimmed ones
    u, v = mesh.uv.T
    np.testing.assert_allclose(mesh.vertices, surface.evaluate(u, v), atol=1e-12, rtol=0)
    np.testing.assert_allclose(mesh.normals, surface.normals(u, v)[0], atol=1e-12, rtol=0)
    assert np.array_equal(np.unique(mesh.faces), np.arange(len(mesh.vertices)))
    # every trim point is a vertex, on its curve where `exact` (crossings and samples)
    on_cut = (mesh.uv[:, None, :] == points[None, :, :]).all(axis=2).any(axis=0)
    assert on_cut.all()
    flat = [c for lp in surface.trims for c in lp]
    offsets = np.r_[0, np.cumsum([len(lp) for lp in surface.trims])]
    which = offsets[loop] + curve
    size = max(np.ptp(d) for d in surface.domain)  # loops leave the domain by 1e-7 of it
    for number in np.unique(which[exact]):
        sel = exact & (which == number)
        np.testing.assert_allclose(flat[number].evaluate(t[sel]), points[sel],
                                   atol=trims.DOMAIN_TOLERANCE * size, rtol=0)
    # patch: each face lies in the knot-span cell its index names
    breaks = [np.unique(k[(k >= d[0]) & (k <= d[1])]) for k, d in
              zip(surface.knots, surface.domain)]
    span_u, span_v = np.divmod(mesh.patch, len(breaks[1]) - 1)
    corner = mesh.uv[mesh.faces]
    for axis, span in ((0, span_u), (1, span_v)):
        lo, hi = breaks[axis][span], breaks[axis][span + 1]
        assert np.all((corner[..., axis] >= lo[:, None]) & (corner[..., axis] <= hi[:, None]))
    return mesh, area, points, loop


# ------------------------------------------------------------------ the impeller

@pytest.fixture(scope="module")
def impeller():
    pytest.importorskip("pyiges")
    from pyiges import examples
    from offset_inspector.core.formats import iges
    entities, _ = iges.read(pathlib.Path(examples.impeller))
    return entities


def test_every_trimmed_face_of_the_impeller_is_cut_along_its_loops(impeller):
    assert len(impeller) == 277 and all(s.trims for s in impeller)
    holes = 0
    for surface in impeller:
        mesh, area, points, loop = check_trimmed(surface)
        # the polygons against the loops' own sampled area (formats.trims): chords differ
        sampled = sum(trims.signed_area(lp) for lp in surface.trims)
        assert area == pytest.approx(sampled, rel=1e-4)
        for k in range(1, len(surface.trims)):  # a hole is a hole: nothing covers it
            holes += 1
            hole = points[loop == k]
            inner = hole.mean(axis=0) + 0.5 * (hole - hole.mean(axis=0))
            assert not covered(mesh, inner).any()
    assert holes == 2


def covered(mesh, q):
    """Which points q (K, 2) lie inside (or on) a face of the mesh in (u, v)."""
    t = mesh.uv[mesh.faces]
    out = np.ones((len(q), len(t)), dtype=bool)
    for k in range(3):
        a, b = t[:, k], t[:, (k + 1) % 3]
        out &= planar_cross(b - a, q[:, None, :] - a) >= -1e-15
    return out.any(axis=1)


# ------------------------------------------------------------------ random loops

def polygon_loop(corners):
    """A closed loop of degree-1 curves through the corners."""
    corners = np.asarray(corners, float)
    return [BSplineCurve(1, [0, 0, 1, 1], [a, b]) for a, b in
            zip(corners, np.roll(corners, -1, axis=0))]


def star_loop(center, radii, degree, split):
    """A star-shaped closed B-spline loop: control points at `radii` about center (equal angle
    steps), clamped, cut into `split` curves (the first and the last control point equal)."""
    angles = np.linspace(0, 2 * np.pi, len(radii), endpoint=False)
    ring = center + radii[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    ring = np.r_[ring, ring[:1]]
    pieces = np.array_split(np.arange(len(ring) - 1), split)
    loop = []
    for piece in pieces:
        pts = ring[piece[0]:piece[-1] + 2]
        d = min(degree, len(pts) - 1)
        inner = np.linspace(0, 1, len(pts) - d + 1)[1:-1]
        loop.append(BSplineCurve(d, np.r_[np.zeros(d + 1), inner, np.ones(d + 1)], pts))
    return loop


@given(seed=st.integers(0, 2**32 - 1), resolution=st.integers(1, 5),
       hole=st.sampled_from(["none", "rectangle", "star", "both"]))
def test_random_star_shaped_loops_with_holes(seed, resolution, hole):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng)
    center = rng.uniform(0.45, 0.55, 2)
    outer = star_loop(center, rng.uniform(0.3, 0.45, int(rng.integers(12, 25))),
                      int(rng.integers(1, 4)), int(rng.integers(1, 4)))
    loops = [outer]
    if hole in ("rectangle", "both"):
        lo = center + rng.uniform(-0.2, -0.1, 2)
        hi = lo + rng.uniform(0.02, 0.1, 2)
        loops.append(polygon_loop([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]],
                                   [hi[0], lo[1]]]))  # clockwise
    if hole in ("star", "both"):
        star = star_loop(center + [0.1, 0.1], rng.uniform(0.03, 0.06, 7), 2, 1)
        loops.append(trims.reverse_loop(star))
    # loops that cross each other or themselves are not trims: star-shaped about the centre
    # (the angle of the finely sampled curve increasing), holes inside the outer loop
    fine = [np.concatenate([c.evaluate(np.linspace(*c.domain, 200)[:-1]) for c in lp])
            for lp in loops]
    turn = np.diff(np.unwrap(np.arctan2(*(fine[0] - center).T[::-1])))
    assume(np.all(turn > 0))
    ring = np.r_[fine[0], fine[0][:1]]
    for hole_ring in fine[1:]:
        assume(tm.inside_loops(hole_ring, ring[:-1], ring[1:]).all())
        assume(np.min(np.linalg.norm(hole_ring[:, None] - ring[None], axis=2)) > 0.01)
    surface.trims = loops
    trims.check_loops(surface, loops)
    mesh, area, points, loop = check_trimmed(surface, resolution)
    areas = loop_areas(points, loop)
    assert areas[0] > 0 and np.all(areas[1:] < 0)
    for k in range(1, len(loops)):
        hole_points = points[loop == k]
        inner = hole_points.mean(axis=0) + 0.5 * (hole_points - hole_points.mean(axis=0))
        assert not covered(mesh, inner).any()
    # the polygons (8 points a span and the crossings) follow the curves: their area near the
    # loops' finely sampled one
    exact = sum(trims.signed_area_of(f) for f in fine)
    assert area == pytest.approx(exact, rel=5e-3)


def test_loop_inside_one_cell_and_a_hole_inside_one_cell():
    """A small loop within one grid cell gets a line through it; a small hole in a cell
    leaves the cell with a hole, not a piece bridged over it."""
    rng = np.random.default_rng(3)
    u, v = np.meshgrid(np.linspace(0, 1, 3), np.linspace(0, 1, 3), indexing="ij")
    points = np.stack([u, v, 0.2 * rng.normal(size=u.shape)], axis=-1)
    knots = [0, 0, 0, 1, 1, 1]
    surface = BSplineSurface((2, 2), (knots, knots), points, rng.uniform(0.5, 2, (3, 3)))
    small = star_loop(np.array([0.5, 0.5]), np.full(6, 0.01), 2, 1)
    surface.trims = [small]
    check_trimmed(surface, 1)
    square = polygon_loop([[0.01, 0.01], [0.99, 0.01], [0.99, 0.99], [0.01, 0.99]])
    surface.trims = [square, trims.reverse_loop(small)]
    mesh, _, points, loop = check_trimmed(surface, 1)
    assert not covered(mesh, np.array([[0.5, 0.5]])).any()


def test_loop_on_the_domain_boundary_covers_the_domain():
    """An outer loop along the domain's boundary (edges on grid lines): the whole domain, cut
    into the grid's cells and no more."""
    surface = random_surface(np.random.default_rng(4))
    (u0, u1), (v0, v1) = surface.domain
    surface.trims = [polygon_loop([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])]
    mesh, area, _, _ = check_trimmed(surface, 3)
    assert area == pytest.approx((u1 - u0) * (v1 - v0), rel=1e-14)


# ------------------------------------------------------------------ rhino3dm

def test_3dm_cap_with_a_hole(tmp_path):
    r = pytest.importorskip("rhino3dm")
    from offset_inspector.core.formats import rhino
    path = tmp_path / "tube.3dm"
    model = r.File3dm()
    tube = r.Extrusion.Create(r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0, 0, 0), 2.0)),
                              3.0, True)
    # rhino3dm 8.35 places an Extrusion's inner profile away from where it is given (the
    # profile (0.3, 0) of tests/core/formats/test_rhino.py's tube lands across the outer
    # circle, caps with crossing loops); this one lands inside, about (-0.3, 0)
    assert tube.AddInnerProfile(r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0, 2.3, 0),
                                                                       0.5)))
    model.Objects.Add(tube)
    assert model.Write(str(path), 8)
    entities, _ = rhino.read(path)
    caps = [e for e in entities if getattr(e, "trims", None)]
    assert len(caps) == 2
    for cap in caps:
        mesh, _, points, loop = check_trimmed(cap, 4)
        xyz = mesh.vertices[mesh.faces]
        area = 0.5 * np.linalg.norm(np.cross(xyz[:, 1] - xyz[:, 0], xyz[:, 2] - xyz[:, 0]),
                                    axis=1).sum()
        # 8 chords a quarter circle (and the crossings): 0.5 % short of the exact area
        assert area == pytest.approx(np.pi * (2.0 ** 2 - 0.5 ** 2), rel=1e-2)
        hole = cap.evaluate(*points[loop == 1].T)
        center = (hole.max(axis=0) + hole.min(axis=0)) / 2
        # no vertex inside the hole's circle; the cut's vertices on it
        distance = np.linalg.norm(mesh.vertices - center, axis=1)
        assert distance.min() == pytest.approx(0.5, rel=1e-12)
        inner = cap.evaluate(*(points[loop == 1].mean(axis=0)[:, None]))
        assert np.linalg.norm(inner - center) < 0.5


# ------------------------------------------------------------------ untrimmed: as before

def untrimmed_reference(surface, resolution, triangles):
    """tessellate_surface before trims (main at 8263502), for the comparison."""
    ru, rv = (resolution, resolution) if np.isscalar(resolution) else resolution
    (p, q), (ku, kv) = surface.degree, surface.knots
    us, cell_u, spans_u = tess.sample_parameters(ku, p, ru)
    vs, cell_v, spans_v = tess.sample_parameters(kv, q, rv)
    normals, degenerate, ders = surface.normals(us, vs, grid=True)
    faces = tess.grid_quads(len(us), len(vs))
    patch = (cell_u[:, None] * spans_v + cell_v[None, :]).ravel()
    if triangles:
        faces, patch = tess.quads_to_triangles(faces, patch)
    uv = np.stack(np.meshgrid(us, vs, indexing="ij"), axis=-1).reshape(-1, 2)
    return ders[0, 0].reshape(-1, 3), faces, normals.reshape(-1, 3), uv, patch, degenerate


@given(seed=st.integers(0, 2**32 - 1), resolution=st.integers(1, 5), triangles=st.booleans(),
       empty=st.booleans())
def test_untrimmed_surfaces_give_the_mesh_of_before(seed, resolution, triangles, empty):
    surface = random_surface(np.random.default_rng(seed))
    if empty:
        surface.trims = []
    mesh = tess.tessellate_surface(surface, resolution, triangles=triangles)
    vertices, faces, normals, uv, patch, degenerate = untrimmed_reference(surface, resolution,
                                                                          triangles)
    for got, want in ((mesh.vertices, vertices), (mesh.faces, faces), (mesh.normals, normals),
                      (mesh.uv, uv), (mesh.patch, patch), (mesh.degenerate, degenerate.ravel())):
        assert np.array_equal(got, want)
    assert mesh.inside.all()


def test_ear_clip_triangulates_simple_polygons():
    comb = np.array([[0, 0], [4, 0], [4, 3], [3, 1], [2, 3], [1, 1], [0, 3]], float)
    xy = np.full((1, 8, 2), np.nan)
    xy[0, :7] = comb
    tri, owner = tm.ear_clip(xy, np.ones(1))
    assert len(tri) == 5 and np.all(owner == 0)
    t = comb[tri]
    a = planar_cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) / 2
    assert np.all(a > 0) and a.sum() == pytest.approx(trims.signed_area_of(comb), rel=1e-14)


def test_crossing_loops_are_an_input_error():
    from offset_inspector.core.errors import InputError
    surface = random_surface(np.random.default_rng(5))
    outer = polygon_loop([[0.2, 0.2], [0.8, 0.2], [0.8, 0.8], [0.2, 0.8]])
    across = polygon_loop([[0.1, 0.4], [0.1, 0.6], [0.5, 0.6], [0.5, 0.4]])  # clockwise
    surface.trims = [outer, across]
    with pytest.raises(InputError, match="cross or touch"):
        tess.tessellate_surface(surface, 3)
