"""IGES files written by core.formats.iges.write (our fixed-format writer) and read back by
pyiges through our reader: entity 128 surfaces, 126 curves and 144 trimmed surfaces with their
142 loops come back with the same control points, weights, knots and trims (1e-12 relative),
for random rational and polynomial splines and for the teapot; the file keeps the fixed
format (80 columns, section letters, the Terminate counts) and its reals read back exactly;
OpenCASCADE, when installed, reads every surface of the files."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt, cad, iges, trims
from offset_inspector.core.splines import revolution
from offset_inspector.core.splines.bspline import BSplineCurve

from ...conftest import TEAPOT
from ..splines.test_triangular_tensor import random_triangle
from ...support import (assert_same_spline, assert_same_trims, occ_read_faces, random_curve,
                        random_surface)
from .test_rhino_write import square_loop, trimmed_surface


def circle_hole(center, radius):
    """A hole: one closed rational quadratic curve (exact circle), clockwise."""
    circle = revolution.arc(center, (1.0, 0.0), (0.0, 1.0), radius, 0.0, 2 * math.pi, "hole")
    return trims.reverse_loop([circle])


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_reals_read_back_exactly(value):
    text = cad.real(value)
    assert "." in text and "e" not in text and len(text.lstrip("-").replace(".", "")
                                                  .split("E")[0].lstrip("0")) <= 17
    assert float(text) == value


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.tuples(st.integers(1, 3), st.integers(1, 3)),
       st.booleans(), st.booleans(), st.booleans())
def test_random_surfaces_curves_and_trims_come_back(tmp_path_factory, seed, degrees, rational,
                                                    clamped, trimmed):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, degrees, rational, clamped)
    if trimmed:
        surface.trims = [square_loop(0.05, 0.95), circle_hole((0.5, 0.5), 0.2)]
    curve = random_curve(rng, int(rng.integers(1, 4)), rational, clamped, dim=3)
    path = tmp_path_factory.mktemp("wiges") / "model.igs"
    assert iges.write(path, [surface, curve], "mm") == []
    (s, c), report = iges.read(path)
    assert report == [] and s.meta["units"] == "mm"
    assert_same_spline(surface, s)
    assert_same_spline(curve, c)
    assert_same_trims(surface, s)


def test_the_file_keeps_the_fixed_format(tmp_path):
    path = tmp_path / "trimmed.igs"
    surface = trimmed_surface(np.random.default_rng(9))
    iges.write(path, [surface], "in")
    lines = open(path).read().splitlines()
    assert all(len(line) == 80 for line in lines)
    letters = "".join(line[72] for line in lines)
    counts = {c: letters.count(c) for c in "SGDP"}
    assert letters == "".join(c * counts[c] for c in "SGDP") + "T"
    assert lines[-1][:32] == "".join(f"{c}{counts[c]:>7}" for c in "SGDP")
    kinds = [int(line[:8]) for line in lines if line[72] == "D"][::2]
    # a 144 on its 128, the square's four 126 and the hole's two (an arc, a line), each loop
    # a 102 in a 142, the pieces first
    assert kinds == [128] + [126] * 4 + [102, 142] + [126] * 2 + [102, 142, 144]
    (read,), _ = iges.read(path)
    assert read.meta["units"] == "in"
    assert_same_trims(surface, read)


def test_the_teapot_goes_through_iges_unchanged(tmp_path):
    patches = bpt.read(TEAPOT)
    path = tmp_path / "teapot.iges"
    count, report = cad.write(path, patches)
    assert count == 32
    assert report == ["the entities have no units in their meta: the IGES file says metres (M)"]
    read, report = cad.read(path)
    assert report == [] and len(read) == 32
    for written, back in zip(patches, read):
        assert_same_spline(written, back)


def test_a_unit_iges_does_not_have_is_refused(tmp_path):
    with pytest.raises(InputError, match="IGES has no unit 'dm'"):
        iges.write(tmp_path / "dm.igs", [random_curve(np.random.default_rng(1), 2, False,
                                                      dim=3)], "dm")
    assert not (tmp_path / "dm.igs").exists()


def occ_faces(path):
    """(faces, valid) of the file as OpenCASCADE's IGES reader transfers it."""
    from OCP.IGESControl import IGESControl_Reader
    return occ_read_faces(path, IGESControl_Reader)


def test_opencascade_reads_every_surface(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    rng = np.random.default_rng(11)
    entities = bpt.read(TEAPOT) + [trimmed_surface(rng)]
    surface = random_surface(rng, (2, 3), True)
    surface.trims = [square_loop(0.05, 0.95), circle_hole((0.5, 0.5), 0.2)]
    entities.append(surface)
    entities.append(random_triangle(12, 3, True)[0].tensor_patch())  # a degenerate edge
    path = tmp_path / "for_occ.igs"
    iges.write(path, entities, "mm")
    faces, valid = occ_faces(path)
    assert faces == len(entities) and valid


@pytest.fixture(scope="module")
def impeller_iges(tmp_path_factory):
    """pyiges's impeller (277 trimmed faces, SolidWorks: 247 on B-spline surfaces, 30 on
    surfaces of revolution, written as B-spline surfaces) read, written by us, read."""
    from pyiges import examples
    entities, _ = iges.read(examples.impeller)
    path = tmp_path_factory.mktemp("impeller") / "impeller.igs"
    count, report = cad.write(path, entities)
    assert count == len(entities) == 277 and report == []
    return entities, path


def test_the_impeller_goes_through_iges_unchanged(impeller_iges):
    entities, path = impeller_iges
    back, report = iges.read(path)
    assert report == [] and len(back) == 277
    for written, read in zip(entities, back):
        assert_same_spline(written, read)
        assert_same_trims(written, read)
        assert read.meta["units"] == written.meta["units"]


def test_opencascade_reads_every_face_of_our_impeller(impeller_iges):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    faces, valid = occ_faces(impeller_iges[1])
    assert faces == 277 and valid


@pytest.mark.parametrize("suffix", [".igs", ".3dm"])
def test_2_d_curves_come_back_at_z_0_and_other_dimensions_are_skipped(tmp_path, suffix):
    rng = np.random.default_rng(13)
    flat, odd = random_curve(rng, 2, True, dim=2), random_curve(rng, 2, True, dim=4)
    path = tmp_path / f"curves{suffix}"
    count, report = cad.write(path, [flat, odd], "mm")
    assert count == 1
    assert report[0] == ("skipped 1 x bspline_curve: a curve of 4-D points (2-D and 3-D ones "
                         "are written)")
    (back,), _ = cad.read(path)
    assert np.all(back.points[:, 2] == 0)
    assert_same_spline(flat, BSplineCurve(back.degree, back.knots, back.points[:, :2],
                                          back.weights), end_knots=True)
