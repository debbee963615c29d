"""Congruent triangles' offsets moved, not computed again (core/methods/bastl/congruence.py):
the moved pieces are exact offsets of their own triangle on the side asked for, they cover
it, a reflection is never used, and a whole surface's offset is the same with and without
the reuse."""
import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.methods.bastl import exact_offset as eo, quadratic_spline as qs
from offset_inspector.core.methods.bastl.congruence import congruent_groups, moved_pieces
from offset_inspector.core.methods.bastl.cover import Cover
from offset_inspector.core.methods.bastl.pieces import _full_trims
from offset_inspector.core.splines.bspline import bounding_box_diagonal
from offset_inspector.core.splines.triangular import TriangularBezier

from ....support import blender_sphere, blender_torus
from .test_exact_offset import assert_covers, assert_exact, example1, example2


def rotation_of(seed):
    """A random proper rotation (QR of a Gaussian matrix, det +1)."""
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def moved(patch, rotation, translation, name):
    return TriangularBezier.canonical(2, patch.points @ rotation.T + translation, name=name)


@pytest.mark.parametrize("distance", [0.25, -0.25])
@pytest.mark.parametrize("example", [example1, example2], ids=["example1", "example2"])
@pytest.mark.parametrize("seed", [3, 11])
def test_moved_pieces_are_the_exact_offset_of_the_moved_triangle(example, seed, distance):
    """The pieces of Example 1 / 2 moved onto a rotated, translated copy are that copy's exact
    offset (every trimmed point at d along its normal, on the side of d) and cover it (through
    cover_parameters: the cover in their meta is turned with them)."""
    patch = example()
    rotation, translation = rotation_of(seed), np.array([0.3, -1.2, 2.0])
    copy = moved(patch, rotation, translation, "copy")
    groups = congruent_groups([patch, copy], 3.0)
    assert groups[0] is None and groups[1] is not None and groups[1][0] == 0
    np.testing.assert_allclose(groups[1][1], rotation, atol=1e-12)
    np.testing.assert_allclose(groups[1][2], translation, atol=1e-12)
    originals = eo.offset_patch(patch, distance)
    pieces = moved_pieces(originals, *groups[1][1:], "copy.offset", patch.name)
    # the turned cover and cones give the same trims (39): g = f(b(s, t)) is invariant
    for original, piece in zip(originals, pieces):
        if original.meta.get("cones"):
            before, after = (_full_trims(Cover.from_meta(p.meta["cover"]),
                                         [None if c is None else (c[0], np.array(c[1]))
                                          for c in p.meta["cones"]])
                             for p in (original, piece))
            for g, h in zip(before, after):
                np.testing.assert_allclose(h.coeffs, g.coeffs, rtol=0,
                                           atol=1e-12 * np.abs(g.coeffs).max())
    assert all(p.meta["congruent_to"] == patch.name for p in pieces)
    assert_exact(copy, pieces, distance, steps=40)
    assert_covers(copy, pieces, distance, steps=30)


def test_a_mirror_image_is_not_congruent():
    """A reflection would put the offset on the other side: a mirrored copy (same distances
    between its control points) gets no motion and is computed on its own."""
    patch = example1()
    mirror = TriangularBezier.canonical(2, patch.points * [1, 1, -1], name="mirror")
    assert congruent_groups([patch, mirror], 3.0) == [None, None]


@given(st.integers(0, 2 ** 31 - 1), st.floats(1e-6, 1e-2))
def test_a_moved_triangle_with_one_point_displaced_is_not_congruent(seed, shift):
    """A copy moved rigidly and then one control point displaced by `shift` of the size gets
    no motion (its residual is above MOTION_TOLERANCE)."""
    rng = np.random.default_rng(seed)
    patch = TriangularBezier.canonical(2, rng.normal(size=(6, 3)), name="p")
    points = patch.points @ rotation_of(seed).T
    points[rng.integers(6)] += shift * 3.0 * rng.normal(size=3) / np.sqrt(3)
    assert congruent_groups([patch, TriangularBezier.canonical(2, points, name="q")],
                            3.0) == [None, None]


def test_blender_sphere_offset_is_the_same_with_and_without_moved_pieces(monkeypatch):
    """Blender's sphere (radius 2) on a 4 x 8 spline at d = 0.5: its triangles come in pairs
    (the half turn about a horizontal axis maps the spline onto itself); the offsets with the
    moved pieces have the same flags and, triangle by triangle, the same sampled distance from the
    surface's offset (10 %: other samples where the covers differ) as the ones computed one by
    one, and every moved piece is exact for its own triangle."""
    sphere = blender_sphere()
    triangles = qs.approximate(sphere, (4, 8), distance=0.5)
    motions = congruent_groups(triangles, 4.0 * np.sqrt(3))
    assert sum(m is not None for m in motions) >= len(triangles) // 2
    reused = eo.offset_entities([sphere], 0.5, grid=(4, 8))
    monkeypatch.setattr(eo, "congruent_groups", lambda tris, size: [None] * len(tris))
    computed = eo.offset_entities([sphere], 0.5, grid=(4, 8))

    def worst(results):
        pieces = [r for r in results if r.meta.get("role") == "offset"]
        out = np.zeros(len(triangles))
        for p in pieces:
            out[p.meta["source_patch"]] = max(out[p.meta["source_patch"]], p.meta["max_error"])
        return out, sum(bool(p.meta.get("flags")) for p in pieces)
    (errors, flagged), (errors2, flagged2) = worst(reused), worst(computed)
    # the same exact offsets, sampled at other points where the covers differ
    np.testing.assert_allclose(errors, errors2, rtol=0.1, atol=1e-6)
    assert flagged == flagged2
    for piece in reused:
        if piece.meta.get("role") == "offset" and "congruent_to" in piece.meta:
            assert_exact(reused[piece.meta["source_patch"]], [piece], 0.5, steps=12)


@pytest.mark.parametrize("shape", ["sphere", "torus"])
def test_blender_s_closed_surfaces_have_splines_as_symmetric_as_they_are(shape):
    """Closed C1 at its seam (quadratic_spline.seam_rows), the spline of Blender's sphere or
    torus on a 4 x 8 grid is invariant under the quarter turns about the axis (8 cells round
    it, 2 a quarter): at least 3/4 of the triangles are moved copies (the sphere also has the
    half turn about a horizontal axis: 7/8). Closed only C0 (before), none was on the torus."""
    surface = blender_sphere() if shape == "sphere" else blender_torus()
    triangles = qs.approximate(surface, (4, 8))
    moved = sum(m is not None for m in congruent_groups(triangles,
                                                         bounding_box_diagonal(surface)))
    assert moved >= (7 if shape == "sphere" else 6) * len(triangles) // 8
