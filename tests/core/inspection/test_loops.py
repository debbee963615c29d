"""The loops of offsets (core.inspection.loops, issue 13 "Found"): the points of S + d N closer
than |d| - tol to the whole base. Truths of exact shapes: a sphere of radius r offset inward by
d > r is looped everywhere, outward nowhere; a torus of tube radius r inward by d > r
everywhere (its distance 2r - d < d), by d < r nowhere; two parallel patches a gap g apart
offset toward each other by d > g/2 are looped where the other face comes nearer (a GLOBAL
loop: the other surface, not their own), exactly where the distance to it is below d, and by
d < g/2 nowhere; a wavy sheet offset past its curvature (d kappa > 1 at its crests) has one
local loop per crest, covering the points where d kappa > 1 and none near the troughs."""
import numpy as np
import pytest

from offset_inspector.core import offset
from offset_inspector.core.errors import InputError
from offset_inspector.core.inspection import diagnostics, loops
from offset_inspector.core.models import primitives

from ...support import flat_patch, wavy_sheet

TOLERANCE = 1e-4


def found(bases, distance, tolerance=TOLERANCE, resolution=12):
    """[(result, inspection, Loops)] of the elber offsets of the bases (the base: all of
    them)."""
    base = loops.base_distance(bases)
    out = []
    for result in offset.offset(bases, "elber", distance, tolerance):
        inspection = diagnostics.inspection_mesh([result], resolution)
        out.append((result, inspection, loops.loops(inspection, base, tolerance)))
    return out


def total_area(inspection):
    return diagnostics.marked_area(inspection.mesh.vertices,
                                   diagnostics.triangles_of(inspection.mesh),
                                   np.ones(len(inspection.mesh.vertices), bool))[1]


@pytest.mark.parametrize("radius", [1.0, 2.5])
def test_a_sphere_offset_inward_past_its_radius_is_all_loop_outward_none(radius):
    # primitives.sphere has outward normals: inward is d < 0
    (_, inspection, inward), = found([primitives.sphere(radius)], -1.4 * radius)
    assert inward.flagged.all() and inward.count == 1
    assert inward.area == pytest.approx(total_area(inspection), rel=1e-12)
    # the inward offset is the sphere of radius 0.4 r about the centre: 0.6 r from the base
    assert np.allclose(inward.distance, 0.6 * radius, atol=TOLERANCE)
    (_, _, outward), = found([primitives.sphere(radius)], 0.5 * radius)
    assert not outward.flagged.any() and outward.count == 0 and outward.area == 0.0
    # (a distance is inf where surely beyond |d| - tol: not looked for)
    assert np.all(outward.distance >= 0.5 * radius - TOLERANCE)


@pytest.mark.parametrize("distance, looped", [(-0.7, True), (-0.3, False), (0.4, False)])
def test_a_torus_is_looped_inward_past_its_tube_radius(distance, looped):
    major, minor = 2.0, 0.5
    (_, _, found_loops), = found([primitives.torus(major, minor)], distance)
    assert found_loops.flagged.all() if looped else not found_loops.flagged.any()
    assert found_loops.count == (1 if looped else 0)
    if looped:
        assert np.allclose(found_loops.distance, 2 * minor - abs(distance), atol=2 * TOLERANCE)
    else:
        assert np.all(found_loops.distance >= abs(distance) - TOLERANCE)


def distance_to_rectangle(points, x0, x1, z):
    """The exact distance from points to the rectangle [x0, x1] x [0, 1] at height z."""
    dx = np.maximum(np.maximum(x0 - points[:, 0], points[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(-points[:, 1], points[:, 1] - 1.0), 0.0)
    return np.sqrt(dx ** 2 + dy ** 2 + (points[:, 2] - z) ** 2)


@pytest.mark.parametrize("distance", [0.3, 0.15 - 2 * TOLERANCE])
def test_two_parallel_faces_loop_where_the_other_comes_nearer(distance):
    gap = 0.3
    lower = flat_patch(0.0, 2.0, 0.0, True, "lower")
    upper = flat_patch(1.0, 3.0, gap, False, "upper")
    results = found([lower, upper], distance, resolution=40)
    for (result, inspection, found_loops), other in zip(results, [(1.0, 3.0, gap),
                                                                   (0.0, 2.0, 0.0)]):
        points = inspection.mesh.vertices
        to_other = distance_to_rectangle(points, *other)
        expected = to_other < distance - TOLERANCE
        # the vertices' own face is exactly d away: only the other face makes a loop
        clear = np.abs(to_other - (distance - TOLERANCE)) > 1e-9
        assert np.array_equal(found_loops.flagged[clear], expected[clear])
        nearest = np.minimum(to_other, distance)
        known = np.isfinite(found_loops.distance)  # (the others: surely beyond d - tol)
        assert np.allclose(found_loops.distance[known], nearest[known], atol=1e-9)
        assert np.all(nearest[~known] >= distance - TOLERANCE - 1e-12)
        assert known[found_loops.flagged].all()
        if distance > gap / 2:
            assert found_loops.count == 1 and 0 < found_loops.area < total_area(inspection)
            # the part facing the other face (its x range) is looped whole
            facing = (points[:, 0] >= 1.0) & (points[:, 0] <= 2.0)
            assert found_loops.flagged[facing].all()
        else:
            assert found_loops.count == 0 and not found_loops.flagged.any()


@pytest.mark.parametrize("crests", [2, 3])
def test_a_wavy_sheet_past_its_curvature_has_one_local_loop_per_crest(crests):
    sheet = wavy_sheet(crests, 0.02)
    # downwards (d < 0) the crests fold: d kappa = 1.6 at their tops (kappa = a (2 pi n)^2)
    kappa_top = 0.02 * (2 * np.pi * crests) ** 2
    distance = -1.6 / kappa_top
    (result, inspection, found_loops), = found([sheet], distance, resolution=24)
    uv = inspection.mesh.uv
    cusp = diagnostics.offset_measures(result, sheet, uv[:, 0], uv[:, 1], distance)[1]
    assert cusp.max() > 1.5
    # where the offset folds well past its focal point the point is nearer than |d| to S
    assert found_loops.flagged[cusp > 1.2].all()
    # nothing near a trough (the base below its mid-height)
    base_z = sheet.evaluate(uv[:, 0], uv[:, 1])[:, 2]
    assert not found_loops.flagged[base_z < 0].any()
    assert found_loops.count == crests
    # a local loop: the nearest point is on the sheet itself, closer than |d|
    assert np.all(found_loops.distance[found_loops.flagged] < abs(distance) - TOLERANCE)


def test_a_variable_distance_is_refused_with_a_clear_error():
    sheet = wavy_sheet(2, 0.02)
    result = offset.offset([sheet], "elber", 0.01, 1e-3)[0]
    inspection = diagnostics.inspection_mesh([result], 4)
    for entity in inspection.entities:
        entity.meta.pop("distance")
    with pytest.raises(InputError, match="constant distance"):
        loops.loops(inspection, loops.base_distance([sheet]), 1e-3)


def test_components_count_welded_vertices_once():
    # two triangles sharing no vertex index but a coincident edge: one component once welded
    triangles = np.array([[0, 1, 2], [3, 4, 5]])
    flagged = np.ones(6, bool)
    assert loops.components(flagged, triangles, np.arange(6)) == 2
    assert loops.components(flagged, triangles, np.array([0, 1, 2, 1, 2, 5])) == 1
    assert loops.components(np.zeros(6, bool), triangles, np.arange(6)) == 0
