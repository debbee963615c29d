"""Bastl Example 3 through the batch command: `offset IN.json --method exact --distance D --grid
3x3 -o OUT` writes the 36 quadratic approximation triangles, then their exact offsets, each
offset pointing (meta source_patch) at its approximation triangle and lying at distance |D|
from that triangle along its normal; each offset's max_error is its distance from the exact
offset of the ORIGINAL surface, both ways, about what an independent measurement finds."""
import subprocess
import sys

import numpy as np
import pytest

from offset_inspector.core.formats import exchange
from offset_inspector.core.methods import fitting
from offset_inspector.core.methods.bastl import quadratic_spline as qs
from offset_inspector.core.geometry.nearest import footpoints
from offset_inspector.core.splines.triangular import TriangularBezier

from ..conftest import ROOT

DISTANCE = 0.1  # below the smallest radius of curvature of the graph, about 0.32
NEWTON_STEPS = 12


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exact")
    surface = qs.example3_surface()
    exchange.write(folder / "in.json", [surface])
    result = subprocess.run(
        [sys.executable, str(ROOT), "offset", str(folder / "in.json"), "--method", "exact",
         "--distance", str(DISTANCE), "--grid", "3x3", "-o", str(folder / "out.json")],
        capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    return surface, exchange.read(folder / "out.json")


def foot_points(patch, points, resolution=40):
    """(u, v) of the nearest points of the (untrimmed, extended) patch to `points`: the
    nearest node of a barycentric lattice, then Newton on (a - p) . a_u = (a - p) . a_v = 0."""
    st_ = np.array([(i, j) for j in range(resolution + 1) for i in range(resolution + 1 - j)],
                   dtype=float) / resolution
    lattice = patch.evaluate(st_[:, 0], st_[:, 1])
    nearest = np.argmin(((points[:, None, :] - lattice[None]) ** 2).sum(-1), axis=1)
    params = st_[nearest]
    for _ in range(NEWTON_STEPS):
        ders = patch.derivatives(params[:, 0], params[:, 1], 2)
        diff = ders[0, 0] - points
        su, sv = ders[1, 0], ders[0, 1]
        grad = np.stack([(su * diff).sum(1), (sv * diff).sum(1)], axis=1)
        h = np.empty((len(points), 2, 2))
        h[:, 0, 0] = (su * su).sum(1) + (ders[2, 0] * diff).sum(1)
        h[:, 0, 1] = h[:, 1, 0] = (su * sv).sum(1) + (ders[1, 1] * diff).sum(1)
        h[:, 1, 1] = (sv * sv).sum(1) + (ders[0, 2] * diff).sum(1)
        params = params - np.linalg.solve(h, grad[:, :, None])[:, :, 0]
    return params


def test_the_output_lists_the_36_approximation_triangles_first(pipeline):
    surface, entities = pipeline
    expected = qs.approximate(surface, (3, 3))
    approximations = entities[:36]
    assert all(isinstance(e, TriangularBezier) and e.meta["role"] == "approximation"
               for e in approximations)
    assert [e.meta["triangle"] for e in approximations] == list(range(36))
    for got, want in zip(approximations, expected):
        assert np.array_equal(got.points, want.points)
        assert got.meta["max_error"] == pytest.approx(want.meta["max_error"], rel=1e-12)
    assert all(e.meta["role"] == "offset" for e in entities[36:])
    # an offset is exact for its triangle, not for the surface: it keeps the triangle's
    # distance from the surface (spline_distance) and measures its own from the surface's
    # offset (max_error, below)
    for piece in entities[36:]:
        triangle = approximations[piece.meta["source_patch"]]
        assert piece.meta["spline_distance"] == triangle.meta["spline_distance"] > 0
        assert triangle.meta["spline_distance"] == triangle.meta["max_error"]
        assert "approximation_error" not in piece.meta
        meta = piece.meta
        assert meta["error_measure"] == "sampled"
        assert meta["max_error"] == max(meta["max_error_to_offset"],
                                        meta["max_error_from_offset"]) >= 0


def test_every_triangle_has_its_exact_offset(pipeline):
    surface, entities = pipeline
    approximations, offsets = entities[:36], entities[36:]
    sources = [piece.meta["source_patch"] for piece in offsets]
    assert sorted(set(sources)) == list(range(36))
    # Bastl Example 3: every triangle of the approximation has a triangular Gauss image.
    assert {piece.meta["gauss_image"] for piece in offsets} == {"triangle"}
    rng = np.random.default_rng(5)
    size = np.ptp(np.concatenate([a.points for a in approximations]), axis=0).max()
    for piece in offsets:
        base = approximations[piece.meta["source_patch"]]
        assert piece.meta["distance"] == DISTANCE
        s, t = rng.random((2, 400))
        s, t = s[s + t <= 1], t[s + t <= 1]
        keep = piece.inside(s, t)
        points = piece.evaluate(s[keep], t[keep])
        assert len(points) > 0
        params = foot_points(base, points)
        feet = base.evaluate(params[:, 0], params[:, 1])
        normals = base.normals(params[:, 0], params[:, 1])[0]
        # c = a(u, v) + d N(u, v) with (u, v) in the triangle: the offset is exact.
        assert np.abs(points - feet - DISTANCE * normals).max() < 1e-9 * size
        bary = np.column_stack([params, 1 - params.sum(axis=1)])
        assert bary.min() > -1e-6


def nearest(points, samples):
    """Index of the nearest sample to each point and its distance (brute force)."""
    d2 = (points ** 2).sum(1)[:, None] - 2 * points @ samples.T + (samples ** 2).sum(1)[None]
    index = np.argmin(d2, axis=1)
    return index, np.linalg.norm(points - samples[index], axis=1)


def lattice(resolution):
    st_ = np.array([(i, j) for j in range(resolution + 1) for i in range(resolution + 1 - j)],
                   dtype=float) / resolution
    return st_[:, 0], st_[:, 1]


def test_max_error_is_the_distance_from_the_original_surfaces_offset(pipeline):
    """Measured independently of fitting.piece_distances: the pieces at random points inside
    their trims to the exact offset through the original surface (the nearest point of S + d N
    to P is S + d N at P's nearest point of S: nearest.footpoints on S), and the exact
    offset on a 41 x 41 grid to the nearest point of a fine lattice of every piece (inside its
    trim): the reported figures agree to a few per cent (the lattice and random samples read
    a little more, resp. less)."""
    surface, entities = pipeline
    offsets = entities[36:]
    rng = np.random.default_rng(3)
    (u0, u1), (v0, v1) = surface.domain
    gu, gv = np.meshgrid(np.linspace(u0, u1, 41), np.linspace(v0, v1, 41), indexing="ij")
    seeds = np.column_stack([gu.ravel(), gv.ravel()])
    grid_points = surface.evaluate(seeds[:, 0], seeds[:, 1])
    to_offset, lattice_points = 0.0, []
    ls, lt = lattice(30)
    for piece in offsets:
        s, t = rng.random((2, 1500))
        s, t = s[s + t <= 1], t[s + t <= 1]
        keep = piece.inside(s, t)
        points = piece.evaluate(s[keep], t[keep])
        start = seeds[nearest(points, grid_points)[0]]
        feet = footpoints(surface, points, start)
        exact = fitting.offset_points(surface, DISTANCE, feet[:, 0], feet[:, 1])
        to_offset = max(to_offset, float(np.linalg.norm(points - exact, axis=1).max()))
        inside = piece.inside(ls, lt)
        lattice_points.append(piece.evaluate(ls[inside], lt[inside]))
    lattice_points = np.concatenate(lattice_points)
    exact = fitting.offset_points(surface, DISTANCE, seeds[:, 0], seeds[:, 1])
    from_offset = max(float(nearest(chunk, lattice_points)[1].max())
                      for chunk in np.array_split(exact, 8))
    reported_to = max(p.meta["max_error_to_offset"] for p in offsets)
    reported_from = max(p.meta["max_error_from_offset"] for p in offsets)
    assert 0.97 * reported_to <= to_offset <= reported_to * (1 + 1e-9)
    assert reported_from * (1 - 1e-9) <= from_offset <= 1.03 * reported_from
    assert max(p.meta["max_error"] for p in offsets) == max(reported_to, reported_from) > 0


def test_a_tolerance_chooses_the_grid_and_the_pieces_meet_it():
    """`offset --method exact --tolerance T` without --grid: the spline's grid is refined
    until its exact offset is within T of the surface's (quadratic_spline.adaptive_grid), and
    the pieces' own measured distance from the exact offset of the original surface (both
    ways) is within T, unflagged. Without a tolerance the default one (1e-3 of the diagonal)
    chooses the grid the same way (a finer one); a piece that misses it is flagged (never
    silent)."""
    from offset_inspector.core import offset
    surface = qs.example3_surface(spans=4)
    diagonal = float(np.linalg.norm(np.ptp(surface.points.reshape(-1, 3), axis=0)))
    tolerance = 1e-2 * diagonal
    results = offset.offset([surface], "exact", DISTANCE, tolerance)
    triangles = [r for r in results if r.meta["role"] == "approximation"]
    pieces = [r for r in results if r.meta["role"] == "offset"]
    assert triangles[0].meta["grid_choice"] == "tolerance"
    assert triangles[0].meta["grid"] != list(qs.default_grid(surface))
    assert max(p.meta["max_error"] for p in pieces) <= tolerance
    assert not any(p.meta.get("flags") for p in pieces)
    assert all(p.meta["tolerance"] == tolerance and "tolerance_default" not in p.meta
               for p in pieces)
    default = offset.offset([surface], "exact", DISTANCE)
    coarse = triangles[0].meta["grid"]
    triangles = [r for r in default if r.meta["role"] == "approximation"]
    pieces = [r for r in default if r.meta["role"] == "offset"]
    assert triangles[0].meta["grid_choice"] == "tolerance"
    assert np.prod(triangles[0].meta["grid"]) > np.prod(coarse)
    assert all(p.meta["tolerance"] == pytest.approx(1e-3 * diagonal) for p in pieces)
    assert all(p.meta["tolerance_default"] for p in pieces)
    missed = [p for p in pieces if p.meta["max_error"] > p.meta["tolerance"]]
    assert all("tolerance not reached" in p.meta["flags"][-1] for p in missed)
