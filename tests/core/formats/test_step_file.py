"""STEP files another program wrote, read on every machine (test_step.py and test_step_trims.py
write their files with OpenCASCADE and are skipped where that is not installed):
tests/data/teapot_occ.stp, the Utah teapot's 32 bicubic Bezier faces as OpenCASCADE 8.0
(cadquery-ocp 8.0.1.1) wrote them, AP214, come back with the teapot's own numbers;
tests/data/trimmed_occ.stp, a teapot patch with two holes (test_step_trims.trimmed_face), comes
back with its loops: the natural boundary counter-clockwise first, the holes clockwise, exactly
the (u, v) points they were made from, and its trimmed tessellation's area near the area of the
trimmed region."""
import numpy as np
import pytest

from offset_inspector.core.formats import bpt, step, trims
from offset_inspector.core.inspection import tessellate

from ...conftest import ROOT, TEAPOT

TEAPOT_STEP = ROOT / "tests" / "data" / "teapot_occ.stp"
TRIMMED_STEP = ROOT / "tests" / "data" / "trimmed_occ.stp"
# the holes of trimmed_occ.stp on teapot patch 5 ([0, 1] x [0, 1]), both run clockwise
POLYGON_HOLE = np.array([(0.3, 0.6), (0.55, 0.7), (0.7, 0.5), (0.6, 0.25), (0.3, 0.3)])
_ANGLES = np.linspace(0.0, -2.0 * np.pi, 9)[:-1]
CURVED_HOLE = np.r_[np.column_stack([0.2 + 0.08 * np.cos(_ANGLES), 0.8 + 0.1 * np.sin(_ANGLES)]),
                    [[0.28, 0.8]]]  # a closed degree-2 B-spline: its last point its first


def trimmed_area(surface, untrimmed=False, spans=16, nodes=16):
    """The area of the trimmed surface, integral of |S_u x S_v| over the (u, v) region, by
    Green's theorem: the integral of F dv around the loops (outer counter-clockwise, holes
    clockwise), F(u, v) the integral of |S_u x S_v| from u0 to u at v; Gauss-Legendre along
    each curve's knot spans (cut in `spans`) and along u on each of the surface's knot spans
    (where |S_u x S_v| is smooth). `untrimmed`: around the domain's boundary instead."""
    from offset_inspector.core.formats.iges import boundary_loop
    loops = [boundary_loop(surface.domain)] if untrimmed else surface.trims
    x, w = np.polynomial.legendre.leggauss(nodes)
    x, w = 0.5 * (x + 1.0), 0.5 * w  # on [0, 1]
    p, knots = surface.degree[0], surface.knots[0]
    u_breaks = np.unique(knots[p:len(knots) - p])
    total = 0.0
    for curve in (c for loop in loops for c in loop):
        breaks = np.unique(curve.knots[curve.degree:len(curve.knots) - curve.degree])
        cuts = np.unique(np.concatenate([np.linspace(a, b, spans + 1)
                                         for a, b in zip(breaks[:-1], breaks[1:])]))
        lengths = np.diff(cuts)
        t = (cuts[:-1, None] + lengths[:, None] * x).ravel()
        weight = (lengths[:, None] * w).ravel()
        point, tangent = curve.derivatives(t, 1)[:2]
        # the inner rule on [u0, u(t)], cut at the surface's knots: (points, spans, nodes)
        lo = np.minimum(u_breaks[None, :-1], point[:, 0, None])
        hi = np.minimum(u_breaks[None, 1:], point[:, 0, None])
        u = lo[..., None] + (hi - lo)[..., None] * x
        v = np.broadcast_to(point[:, 1, None, None], u.shape)
        ders = surface.derivatives(u.ravel(), v.ravel(), 1)
        jacobian = np.linalg.norm(np.cross(ders[1, 0], ders[0, 1]), axis=1).reshape(u.shape)
        inner = ((jacobian * w).sum(axis=2) * (hi - lo)).sum(axis=1)
        total += float(np.sum(inner * tangent[:, 1] * weight))
    return total


def test_the_teapot_written_by_opencascade_reads_back_exactly():
    assert b"Open CASCADE STEP processor" in TEAPOT_STEP.read_bytes()[:400]
    patches = bpt.read(TEAPOT)
    back, report = step.read(TEAPOT_STEP)
    assert report == [] and len(back) == len(patches) == 32
    for a, b in zip(patches, back, strict=True):
        assert b.degree == a.degree == (3, 3) and b.weights is None
        assert np.array_equal(a.points, b.points)
        assert all(np.array_equal(x, y) for x, y in zip(a.knots, b.knots))
        assert b.meta["units"] == "mm" and b.meta["unit_scale"] == 1e-3
        assert not getattr(b, "trims", None)


def test_a_face_with_holes_written_by_opencascade_reads_with_its_loops():
    assert b"Open CASCADE STEP processor" in TRIMMED_STEP.read_bytes()[:400]
    (surface,), report = step.read(TRIMMED_STEP)
    assert report == []
    assert np.array_equal(surface.points, bpt.read(TEAPOT)[5].points)
    outer, polygon, curved = surface.trims
    assert trims.signed_area(outer) == pytest.approx(1.0, rel=1e-15)
    assert len(outer) == 4 and all(c.degree == 1 for c in outer)
    corners = np.concatenate([c.points[:1] for c in outer])
    assert {tuple(p) for p in corners.tolist()} == {(0, 0), (1, 0), (1, 1), (0, 1)}
    # the polygon hole: its five edges from the points it was made from, clockwise
    starts = np.concatenate([c.points[:1] for c in polygon])
    shift = int(np.flatnonzero((starts == POLYGON_HOLE[0]).all(axis=1))[0])
    assert np.array_equal(np.roll(starts, -shift, axis=0), POLYGON_HOLE)
    assert trims.signed_area(polygon) == pytest.approx(trims.signed_area_of(POLYGON_HOLE),
                                                       rel=1e-14) and trims.signed_area(polygon) < 0
    # the curved hole: one closed degree-2 curve, the control points it was made from (the
    # file's reals have 12 significant digits)
    (ring,) = curved
    assert ring.degree == 2 and np.allclose(ring.points, CURVED_HOLE, rtol=0, atol=1e-12)
    assert trims.signed_area(curved) < 0 and surface.meta["trim_gap"] <= 1e-9
    # the trimmed tessellation covers the trimmed region: its area near the exact one (chords)
    mesh = tessellate.tessellate_surface(surface, 8, triangles=True)
    corners = mesh.vertices[mesh.faces]
    meshed = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                           corners[:, 2] - corners[:, 0]), axis=1).sum()
    assert meshed == pytest.approx(trimmed_area(surface), rel=2e-3)
