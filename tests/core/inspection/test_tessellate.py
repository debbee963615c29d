"""Tessellation: vertices on the surface, exact unit normals, faces inside knot-span cells,
collapsed edges, triangular patches with trims, merging."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.inspection import tessellate as tess
from offset_inspector.core.splines import bezier, knot_ops, triangular as tri
from offset_inspector.core.splines.bspline import BSplineSurface

from ...conftest import TEAPOT
from ...support import planar_cross


def random_knots(rng, degree, count):
    """A clamped knot vector on [0, 1] with random interior knots, some of them repeated."""
    inner = np.sort(rng.choice(np.round(rng.uniform(0.05, 0.95, 4), 3), count - degree - 1))
    return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])


def random_surface(rng, degrees=(3, 2), shape=(7, 5), rational=True):
    (p, q), (nu, nv) = degrees, shape
    grid = np.stack(np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="ij"), -1)
    points = np.concatenate([grid, 0.2 * rng.normal(size=(nu, nv, 1))], axis=2)
    weights = rng.uniform(0.5, 2.0, shape) if rational else None
    return BSplineSurface(degrees, (random_knots(rng, p, nu), random_knots(rng, q, nv)), points,
                          weights)


def face_normals(mesh):
    """Geometric normal of each face from its diagonals (quads) or edges (triangles)."""
    v = mesh.vertices[mesh.faces]
    if mesh.faces.shape[1] == 4:
        return np.cross(v[:, 2] - v[:, 0], v[:, 3] - v[:, 1])
    return np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])


@given(seed=st.integers(0, 2**32 - 1), resolution=st.integers(1, 5),
       triangles=st.booleans())
def test_surface_mesh_is_exact_and_respects_knot_spans(seed, resolution, triangles):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng)
    mesh = tess.tessellate_surface(surface, resolution, triangles=triangles)
    breaks = [np.unique(k) for k in surface.knots]
    spans = [len(b) - 1 for b in breaks]
    rows, cols = spans[0] * resolution + 1, spans[1] * resolution + 1
    assert mesh.vertices.shape == (rows * cols, 3) and mesh.uv.shape == (rows * cols, 2)
    assert len(mesh.faces) == (rows - 1) * (cols - 1) * (2 if triangles else 1)
    assert mesh.faces.shape[1] == (3 if triangles else 4)
    assert mesh.patch_count == spans[0] * spans[1]
    # every vertex lies on the surface at its (u, v), with the evaluator's unit normal
    u, v = mesh.uv.T
    np.testing.assert_allclose(mesh.vertices, surface.evaluate(u, v), atol=1e-12, rtol=0)
    normals, degenerate, _ = surface.normals(u, v)
    np.testing.assert_allclose(mesh.normals, normals, atol=1e-12, rtol=0)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-12, rtol=0)
    assert not mesh.degenerate.any() and not degenerate.any()
    # every knot value is a sample line, and each face lies in the cell its patch index names
    for axis in range(2):
        assert np.all(np.isin(breaks[axis], mesh.uv[:, axis]))
    span_u, span_v = np.divmod(mesh.patch, spans[1])
    face_uv = mesh.uv[mesh.faces]  # (F, corners, 2)
    for axis, span in ((0, span_u), (1, span_v)):
        lo, hi = breaks[axis][span], breaks[axis][span + 1]
        assert np.all((face_uv[..., axis] >= lo[:, None]) & (face_uv[..., axis] <= hi[:, None]))
    assert np.array_equal(np.unique(mesh.patch), np.arange(mesh.patch_count))
    # faces wind counter-clockwise in (u, v), i.e. around S_u x S_v
    t = face_uv
    assert np.all(planar_cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) > 0)


@pytest.mark.parametrize("triangles", [False, True])
def test_surface_faces_wind_around_the_normal(triangles):
    surface = random_surface(np.random.default_rng(12))
    mesh = tess.tessellate_surface(surface, 6, triangles=triangles)
    corner_normals = mesh.normals[mesh.faces].mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", face_normals(mesh), corner_normals) > 0)


def test_patch_index_is_the_bezier_piece_of_knot_ops():
    """Face f's vertices are points of Bezier piece patch[f] of knot_ops.bezier_pieces, at their
    (u, v) mapped onto that piece's parameter intervals."""
    surface = random_surface(np.random.default_rng(13), rational=False)
    mesh = tess.tessellate_surface(surface, 3)
    pieces = knot_ops.bezier_pieces(surface)
    spans_v = pieces.points.shape[1]
    for face, patch in zip(mesh.faces, mesh.patch):
        iu, iv = divmod(patch, spans_v)
        (u0, u1), (v0, v1) = pieces.intervals[0][iu], pieces.intervals[1][iv]
        u, v = mesh.uv[face].T
        local = bezier.evaluate_patch(pieces.points[iu, iv], (u - u0) / (u1 - u0),
                                      (v - v0) / (v1 - v0))
        np.testing.assert_allclose(local, mesh.vertices[face], atol=1e-12, rtol=0)


def test_sample_parameters_put_a_line_on_every_knot():
    knots = [0, 0, 0, 0.25, 0.25, 0.7, 1, 1, 1]
    params, cell_span, count = tess.sample_parameters(knots, 2, 3)
    assert count == 3
    np.testing.assert_allclose(params, [0, 1 / 12, 2 / 12, 0.25, 0.4, 0.55, 0.7, 0.8, 0.9, 1],
                               rtol=0, atol=1e-15)
    assert cell_span.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2]


def collapsed_dome(rational, apex_end):
    """A bicubic dome whose first (apex_end 0) or last (1) row of control points is its apex,
    so S_v = 0 along u = apex_end."""
    angles = np.linspace(0, np.pi, 4)
    radius = np.array([0.0, 0.5, 0.9, 1.0])
    height = np.array([1.0, 1.0, 0.6, 0.0])
    points = np.stack([radius[:, None] * np.cos(angles), radius[:, None] * np.sin(angles),
                       np.broadcast_to(height[:, None], (4, 4))], axis=-1)
    weights = np.random.default_rng(5).uniform(0.5, 2, (4, 4)) if rational else None
    if apex_end == 1:
        points = points[::-1]
        weights = None if weights is None else weights[::-1]
    knots = [0, 0, 0, 0, 1, 1, 1, 1]
    return BSplineSurface((3, 3), (knots, knots), points, weights, name="dome")


@pytest.mark.parametrize("apex_end", [0, 1])
@pytest.mark.parametrize("rational", [False, True])
def test_collapsed_edge_gets_finite_limit_normals(rational, apex_end):
    surface = collapsed_dome(rational, apex_end)
    mesh = tess.tessellate_surface(surface, 6)
    apex = mesh.uv[:, 0] == apex_end
    assert apex.sum() == 7
    np.testing.assert_allclose(mesh.vertices[apex], np.broadcast_to([0, 0, 1], (7, 3)),
                               atol=1e-15, rtol=0)
    su_sv = surface.derivatives(mesh.uv[apex, 0], mesh.uv[apex, 1], 1)
    np.testing.assert_allclose(su_sv[0, 1], 0, atol=1e-12, rtol=0)  # the edge is collapsed
    assert np.all(np.isfinite(mesh.normals)) and not mesh.degenerate.any()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-12, rtol=0)
    # the apex normal is the limit of the normals just inside, along each v line
    inside_u = np.full(7, 1e-7 if apex_end == 0 else 1 - 1e-7)
    inner, _, _ = surface.normals(inside_u, mesh.uv[apex, 1])
    np.testing.assert_allclose(mesh.normals[apex], inner, atol=1e-5, rtol=0)
    # the apex is smooth (the first two rows are coplanar): the limit normal is +-z everywhere
    sign = 1 if apex_end == 0 else -1
    np.testing.assert_allclose(mesh.normals[apex], np.broadcast_to([0, 0, sign], (7, 3)),
                               atol=1e-12, rtol=0)


def test_teapot_merges_into_one_mesh_with_limit_normals_on_collapsed_edges():
    patches = bpt.read(TEAPOT)
    parts = [tess.tessellate_surface(p, 4) for p in patches]
    mesh = tess.merge(parts)
    assert mesh.patch_count == 32 and np.array_equal(np.unique(mesh.patch), np.arange(32))
    assert len(mesh.vertices) == 32 * 25 and len(mesh.faces) == 32 * 16
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-12, rtol=0)
    assert not mesh.degenerate.any()
    collapsed = 0
    for number, (patch, part) in enumerate(zip(patches, parts)):
        # each part's faces still point at its own vertices
        np.testing.assert_array_equal(mesh.vertices[mesh.faces[mesh.patch == number]],
                                      part.vertices[part.faces])
        u, v = part.uv.T
        first = patch.derivatives(u, v, 1)
        collapsed += np.sum(np.minimum(np.linalg.norm(first[1, 0], axis=1),
                                       np.linalg.norm(first[0, 1], axis=1)) < 1e-12)
        # every normal, on collapsed edges too, is the limit of the normals just inside
        inner, _, _ = patch.normals(np.clip(u, 1e-7, 1 - 1e-7), np.clip(v, 1e-7, 1 - 1e-7))
        np.testing.assert_allclose(part.normals, inner, atol=1e-5, rtol=0)
    assert collapsed >= 10  # the lid top and the bottom have collapsed edges


# ------------------------------------------------------------------ triangular patches

def gentle_triangle(degree=3, trim=None):
    rng = np.random.default_rng(degree)
    idx = tri.canonical_indices(degree)
    points = np.column_stack([idx[:, :2] / degree, 0.1 * rng.normal(size=len(idx))])
    return tri.TriangularBezier(degree, idx, points, rng.uniform(0.5, 2, len(idx)), trim=trim)


@pytest.mark.parametrize("resolution", [1, 2, 7])
def test_triangular_mesh_is_exact(resolution):
    patch = gentle_triangle()
    mesh = tess.tessellate_triangular(patch, resolution)
    r = resolution
    assert mesh.vertices.shape == ((r + 1) * (r + 2) // 2, 3) and mesh.faces.shape == (r * r, 3)
    u, v = mesh.uv.T
    np.testing.assert_allclose(np.sort(np.round(u * r + v * r * (r + 1))),
                               np.sort([i + j * (r + 1) for i in range(r + 1)
                                        for j in range(r + 1 - i)]), atol=1e-9, rtol=0)
    np.testing.assert_allclose(mesh.vertices, patch.evaluate(u, v), atol=1e-12, rtol=0)
    np.testing.assert_allclose(mesh.normals, patch.normals(u, v)[0], atol=1e-12, rtol=0)
    assert mesh.inside.all() and np.all(mesh.patch == 0)
    assert np.all(np.einsum("ij,ij->i", face_normals(mesh), mesh.normals[mesh.faces].mean(1)) > 0)
    # the triangles tile the domain: their (u, v) areas add up to 1/2, none is flipped
    t = mesh.uv[mesh.faces]
    areas = planar_cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]) / 2
    assert np.all(areas > 0) and areas.sum() == pytest.approx(0.5, abs=1e-14)


def test_trimmed_triangular_mesh_drops_triangles_outside():
    trim = [([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [1.0, -1.0, 0.0])]  # u - v >= 0
    patch = gentle_triangle(trim=trim)
    full = tess.tessellate_triangular(gentle_triangle(), 8)
    mesh = tess.tessellate_triangular(patch, 8)
    u, v = mesh.uv.T
    np.testing.assert_array_equal(mesh.inside, u >= v - 1e-12)
    assert np.array_equal(np.unique(mesh.faces), np.arange(len(mesh.vertices)))  # all used
    assert np.all(mesh.inside[mesh.faces].any(axis=1))
    np.testing.assert_allclose(mesh.vertices, patch.evaluate(u, v), atol=1e-12, rtol=0)
    # a full triangle is dropped exactly when all its vertices are outside
    full_u, full_v = full.uv[full.faces][..., 0], full.uv[full.faces][..., 1]
    kept = np.any(full_u >= full_v - 1e-12, axis=1)
    assert len(mesh.faces) == kept.sum() < len(full.faces)


def test_merge_offsets_vertices_and_patches_and_mixes_faces():
    rng = np.random.default_rng(11)
    surface = random_surface(rng)
    quads = tess.tessellate_surface(surface, 2)
    triangles = tess.tessellate_triangular(gentle_triangle(), 3)
    mesh = tess.merge([quads, triangles, triangles])
    assert mesh.faces.shape[1] == 3
    assert len(mesh.vertices) == len(quads.vertices) + 2 * len(triangles.vertices)
    assert len(mesh.faces) == 2 * len(quads.faces) + 2 * len(triangles.faces)
    assert mesh.patch_count == quads.patch_count + 2
    last = mesh.patch == quads.patch_count + 1
    np.testing.assert_array_equal(mesh.vertices[mesh.faces[last]],
                                  triangles.vertices[triangles.faces])
    np.testing.assert_array_equal(np.unique(mesh.patch), np.arange(mesh.patch_count))
    same = tess.merge([quads, quads])
    assert same.faces.shape[1] == 4 and same.patch_count == 2 * quads.patch_count
