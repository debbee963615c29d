"""IGES 143 (bounded surface, IGES 5.3 Sec. 4.33) with its 141 boundaries (Sec. 4.31), read
like a 144. OpenCASCADE's IGES writer (IGESControl_Writer) writes faces as 144 (face mode) or
510 (B-rep mode), never a 143, so these files are written by the test itself with the
project's fixed-format writer (iges.Directory, iges.file_text) in the entity layout of the
standard: a 143 (TYPE, the surface, N, N pointers to 141s), each 141 (TYPE, PREF, the surface,
N, then per curve its model-space curve, its sense flag, K and K parameter-space curves).

The surface is a flat bilinear patch S(u, v) = O + u a + v b, so a parameter-space curve's
model-space curve is its control points through the same affine map (exact) and a trimmed
area is the (u, v) area times |a x b| exactly: a square [0.1, 0.9]^2 (one side given as two
parameter-space pieces) with an exact rational circle as a hole."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import iges, trims
from offset_inspector.core.splines.bspline import BSplineCurve

from ...support import assert_same_trims
from .test_iges_write import circle_hole
from .test_rhino_write import square_loop
from .test_step_file import trimmed_area

ORIGIN, A, B = np.array([1.0, 2.0, 3.0]), np.array([4.0, 0.0, 1.0]), np.array([0.5, 3.0, 0.0])
PATCH = iges.BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]),
                            [[ORIGIN, ORIGIN + B], [ORIGIN + A, ORIGIN + A + B]])
RADIUS = 0.2
EXACT_AREA = (0.8 ** 2 - math.pi * RADIUS ** 2) * float(np.linalg.norm(np.cross(A, B)))
DEPENDENT, PARAMETRIC = iges.DEPENDENT, iges.PARAMETRIC


def outer_loop():
    """The square [0.1, 0.9]^2 counter-clockwise, its first side cut in two pieces."""
    first, *others = square_loop(0.1, 0.9)
    half = 0.5 * (first.points[0] + first.points[1])
    return [BSplineCurve(1, [0, 0, 1, 1], [first.points[0], half]),
            BSplineCurve(1, [0, 0, 1, 1], [half, first.points[1]]), *others]


def hole_loop():
    """The circle of RADIUS about (0.5, 0.5), clockwise, in two halves (each exact)."""
    (circle,) = circle_hole((0.5, 0.5), RADIUS)
    # its four 90-degree pieces (knots double between them), cut after the second, each half
    # on [0, 1] (a linear change of parameter: the same points)
    assert len(circle.points) == 9 and len(np.unique(circle.knots)) == 5
    p, w = circle.points, circle.weights
    return [BSplineCurve(2, [0, 0, 0, .5, .5, 1, 1, 1], p[:5], w[:5]),
            BSplineCurve(2, [0, 0, 0, .5, .5, 1, 1, 1], p[4:], w[4:])]


def model_curve(curve):
    """The curve of (u, v) on the patch, in model space (exact: the patch is affine)."""
    points = ORIGIN + curve.points[:, :1] * A + curve.points[:, 1:2] * B
    return BSplineCurve(curve.degree, curve.knots, points, curve.weights)


def write_bounded(path, loops, senses, order, *, kind=1, plane=False, pieces_of=None):
    """A file of one 143 on PATCH (or, `plane`, on the 108 plane of PATCH) bounded by the
    loops, listed in `order`; each loop's curve i written reversed with sense flag 2 where
    senses[loop][i] is 2; kind 0: the 141s list model-space curves only. `pieces_of`: (loop,
    first curve) of two consecutive curves given as one model-space curve's two
    parameter-space curves (K = 2)."""
    directory = iges.Directory()
    if plane:
        normal = np.cross(A, B) / np.linalg.norm(np.cross(A, B))
        surface = directory.add(108, [iges.real(x) for x in (*normal, normal @ ORIGIN)]
                                + ["0", "0.", "0.", "0.", "0."], DEPENDENT)
    else:
        surface = directory.add(128, iges.surface_parameters(PATCH), DEPENDENT)
    boundaries = []
    for index in order:
        fields, count, i = [], 0, 0
        loop = loops[index]
        while i < len(loop):
            together = 2 if pieces_of == (index, i) else 1
            sense = senses[index][i]
            curves = loop[i:i + together]
            if sense == 2:
                curves = trims.reverse_loop(curves)
            model = model_curve(curves[0]) if together == 1 else None
            if model is None:  # one model-space line across both pieces
                ends = [trims.end_points(curves[0])[0], trims.end_points(curves[-1])[1]]
                model = model_curve(BSplineCurve(1, [0, 0, 1, 1], ends))
            model_ref = directory.add(126, iges.curve_parameters(model), DEPENDENT)
            refs = [directory.add(126, iges.curve_parameters(c), PARAMETRIC) for c in curves]
            fields += [str(model_ref), str(sense)] + ([str(len(refs))] + [str(r) for r in refs]
                                                      if kind else ["0"])
            count, i = count + 1, i + together
        boundaries.append(directory.add(141, [str(kind), "2" if kind else "1", str(surface),
                                              str(count)] + fields, DEPENDENT))
    directory.add(143, [str(kind), str(surface), str(len(boundaries))]
                  + [str(b) for b in boundaries])
    largest = float(np.abs(PATCH.points).max())
    path.write_text(iges.file_text(directory, "mm", largest, path.name))
    return path


@settings(max_examples=12, deadline=None)
@given(st.lists(st.sampled_from([1, 2]), min_size=7, max_size=7), st.booleans(),
       st.booleans(), st.booleans())
def test_bounded_surface_reads_its_loops_whatever_the_senses_and_order(
        tmp_path_factory, senses, hole_first, outer_clockwise, split):
    """For every sense flag of every curve, either order of the boundaries and either
    direction of the outer one, the 143 reads the square with its hole: the same loops as
    written (outer counter-clockwise first, the hole clockwise, the reversed curves turned
    back exactly) and the exact trimmed area."""
    outer, hole = outer_loop(), hole_loop()
    loops = [trims.reverse_loop(outer) if outer_clockwise else outer, hole]
    flags = [senses[:5], senses[5:]]
    path = write_bounded(tmp_path_factory.mktemp("b143") / "bounded.igs", loops, flags,
                         [1, 0] if hole_first else [0, 1],
                         pieces_of=(0, 3 if outer_clockwise else 0) if split else None)
    (face,), report = iges.read(path)
    assert report == [] and face.meta["source_entity"].startswith("D")
    expected = iges.BSplineSurface(PATCH.degree, PATCH.knots, PATCH.points)
    expected.trims = [outer, hole]
    assert_same_trims(expected, face)
    assert np.array_equal(face.points, PATCH.points)
    assert abs(trimmed_area(face) - EXACT_AREA) <= 1e-12 * EXACT_AREA


def test_a_bounded_plane_reads_its_model_space_curves_exactly(tmp_path):
    """A 143 on a 108 plane: the 141s' model-space curves mapped into the plane (exact), the
    hole listed first yet read as a hole; the exact area, on the plane of PATCH."""
    path = write_bounded(tmp_path / "plane.igs", [outer_loop(), hole_loop()],
                         [[1, 2, 1, 1, 2], [2, 1]], [1, 0], plane=True)
    (face,), report = iges.read(path)
    assert report == [] and len(face.trims) == 2
    assert [len(loop) for loop in face.trims] == [5, 2]
    assert abs(trimmed_area(face) - EXACT_AREA) <= 1e-12 * EXACT_AREA
    normal = np.cross(A, B) / np.linalg.norm(np.cross(A, B))
    corners = face.points.reshape(-1, 3)
    assert np.abs((corners - ORIGIN) @ normal).max() <= 1e-12 * np.abs(corners).max()


def test_model_space_boundaries_on_a_flat_patch_are_mapped_exactly(tmp_path):
    """TYPE 0 (model-space curves only) on PATCH, a flat 128 parallelogram: its affine map's
    inverse takes the curves into (u, v) exactly, so the loops and the area are exact."""
    path = write_bounded(tmp_path / "model.igs", [outer_loop(), hole_loop()],
                         [[1, 1, 2, 1, 1], [1, 2]], [1, 0], kind=0)
    (face,), report = iges.read(path)
    assert report == [] and [len(loop) for loop in face.trims] == [5, 2]
    expected = iges.BSplineSurface(PATCH.degree, PATCH.knots, PATCH.points)
    expected.trims = [outer_loop(), hole_loop()]
    assert_same_trims(expected, face, relative=1e-14)
    assert abs(trimmed_area(face) - EXACT_AREA) <= 1e-12 * EXACT_AREA


def test_model_space_boundaries_on_a_curved_surface_read_on_natural_bounds_counted(tmp_path):
    """TYPE 0 on a bilinear patch that is not flat (a corner lifted: its iso-lines are still
    straight, so the square's model-space sides are exact lines): no exact route into (u, v),
    so the surface on its natural bounds, said in its meta and counted in the report."""
    points = PATCH.points.copy()
    points[1, 1] += 2.0 * np.cross(A, B) / np.linalg.norm(np.cross(A, B))
    curved = iges.BSplineSurface(PATCH.degree, PATCH.knots, points)
    sides = [BSplineCurve(1, [0, 0, 1, 1], curved.evaluate(c.points[:, 0], c.points[:, 1]))
             for c in square_loop(0.1, 0.9)]
    directory = iges.Directory()
    surface = directory.add(128, iges.surface_parameters(curved), DEPENDENT)
    fields = []
    for side in sides:
        fields += [str(directory.add(126, iges.curve_parameters(side), DEPENDENT)), "1", "0"]
    boundary = directory.add(141, ["0", "1", str(surface), str(len(sides))] + fields, DEPENDENT)
    directory.add(143, ["0", str(surface), "1", str(boundary)])
    path = tmp_path / "curved.igs"
    path.write_text(iges.file_text(directory, "mm", float(np.abs(points).max()), path.name))
    (face,), report = iges.read(path)
    assert not getattr(face, "trims", None) and "trims_not_read" in face.meta
    assert np.array_equal(face.points, points)
    assert report == ["read 1 x entity 143 (bounded surface) on its natural bounds: boundaries "
                      "(141) with model-space curves only, no exact route onto the surface's "
                      "(u, v) (meta trims_not_read)"]


def test_a_bounded_surface_with_a_bad_sense_flag_is_one_clear_error(tmp_path):
    path = write_bounded(tmp_path / "bad.igs", [outer_loop(), hole_loop()],
                         [[1, 1, 3, 1, 1], [1, 1]], [0, 1])
    with pytest.raises(InputError, match=r"entity 141 at directory line \d+: a curve's sense "
                       r"flag is 3, not 1 or 2$"):
        iges.read(path)
