"""The join search over many surfaces (core.diagnostics._joins with core.boundary.join_candidates,
issue 18): it tries only the pairs whose corners can coincide, and finds exactly the joins the
search over all pairs finds, in the same order, on models with joins (the teapot's 32 patches,
the bottle, a grid of patches cut from one surface, pieces moved just inside / outside the
coincidence tolerance)."""
import functools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import boundary
from offset_inspector.core.inspection import diagnostics
from offset_inspector.core.models import models
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.errors import InputError
from offset_inspector.core.models.models import uniform_clamped_knots

from ...conftest import TEAPOT


def all_pairs_joins(surfaces):
    """The search before join_candidates: every pair i < j, then each surface's seams."""
    found = []
    for i, a in enumerate(surfaces):
        for j in range(i + 1, len(surfaces)):
            try:
                common = boundary.common_boundary_or_none(a, surfaces[j])
            except InputError:
                common = None
            if common is not None:
                found.append((i, j, common))
        found += [(i, i, seam) for seam in boundary.seams(a)]
    return found


def key(joins):
    return [(i, j, c.edge_a, c.edge_b, c.reversed, c.max_distance, c.samples_b.tobytes())
            for i, j, c in joins]


def patch_grid(side, gap=0.0, height=0.1, rng=None):
    """side x side bicubic patches of one height field z(x, y) (gap 0: neighbours share their
    edges exactly), some reversed in u so that their common edges run the other way."""
    knots = uniform_clamped_knots(4)
    out = []
    for i in range(side * side):
        x0, y0 = (i % side) * (1 + gap), (i // side) * (1 + gap)
        s = np.linspace(0, 1, 4)
        x, y = np.meshgrid(x0 + s, y0 + s, indexing="ij")
        net = np.stack([x, y, height * np.sin(3 * x) * np.cos(2 * y)], -1)
        if rng is not None and rng.random() < 0.3:
            net = net[::-1]
        out.append(BSplineSurface((3, 3), (knots, knots), net, name=f"p{i}"))
    return out


MODELS = {"teapot": lambda: bpt.read(TEAPOT), "bottle": models.bottle,
          "grid 5x5": lambda: patch_grid(5, rng=np.random.default_rng(1)),
          "grid apart": lambda: patch_grid(4, gap=0.5)}


@functools.lru_cache(maxsize=None)
def model(name):
    """(surfaces, their joins by the search over all pairs), made once per test session."""
    surfaces = MODELS[name]()
    return surfaces, all_pairs_joins(surfaces)


@pytest.mark.parametrize("name", ["teapot", "bottle", "grid 5x5", "grid apart"])
def test_the_joins_found_are_those_of_the_search_over_all_pairs(name):
    surfaces, expected = model(name)
    found = list(diagnostics._joins(surfaces, {}))
    assert key(found) == key(expected)
    pairs = [(i, j) for i, j, _ in found if i != j]
    if name == "grid apart":
        assert pairs == []
    else:
        assert pairs  # the model has joins
    if name == "grid 5x5":  # 2 * 5 * 4 shared edges
        assert len(pairs) == 40


def test_the_teapot_joins_are_found_from_few_candidates():
    surfaces, joins = model("teapot")
    candidates = boundary.join_candidates(surfaces)
    joined = {(i, j) for i, j, _ in joins if i != j}
    assert joined <= set(candidates)
    assert candidates == sorted(set(candidates))
    assert all(i < j for i, j in candidates)
    # far fewer than the 496 pairs of 32 patches (corners shared only with neighbours; the
    # lid's and the bottom's poles gather 4 patches each)
    assert len(candidates) < 0.3 * 32 * 31 / 2


def test_a_grid_of_separate_patches_has_no_candidate():
    assert boundary.join_candidates(patch_grid(10, gap=0.2)) == []


@settings(max_examples=15)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 4.0), st.floats(-3, 3))
def test_pieces_moved_about_the_tolerance_join_as_the_all_pairs_search_says(seed, shift, scale):
    """A 2x2 grid scaled by 10^scale, one patch moved by `shift` times 1e-6 of the model size
    (the coincidence tolerance is 1e-6 of the two surfaces' size): the joins still those the
    search over all pairs finds, whichever side of the tolerance the move lands."""
    rng = np.random.default_rng(seed)
    surfaces = patch_grid(2, rng=rng)
    size = 10.0 ** scale
    surfaces = [BSplineSurface(s.degree, s.knots, s.points * size + 7.0 * size, name=s.name)
                for s in surfaces]
    moved = int(rng.integers(len(surfaces)))
    direction = rng.normal(size=3)
    step = shift * 1e-6 * boundary.model_size(*surfaces) * direction / np.linalg.norm(direction)
    s = surfaces[moved]
    surfaces[moved] = BSplineSurface(s.degree, s.knots, s.points + step, name=s.name)
    assert key(diagnostics._joins(surfaces, {})) == key(all_pairs_joins(surfaces))


def test_the_vertex_groups_are_those_of_a_scan_per_entity():
    inspection = diagnostics.inspection_mesh(patch_grid(3), 4)
    for index, where in enumerate(inspection.vertex_groups()):
        np.testing.assert_array_equal(where, np.flatnonzero(inspection.owner == index))
