"""STEP AP214 files written by core.formats.step.write and read back by our Part 21 reader:
B_SPLINE_SURFACE_WITH_KNOTS faces (the rational complex form too) on their natural bounds
come back with the same control points, weights and knots (1e-12 relative) for random
surfaces (clamped or not) and the teapot, in the file's unit; what this writer does not take
(curves, trimmed surfaces) is counted by cad.write; OpenCASCADE, when installed, reads every
face into a valid shape."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt, cad, step

from ...conftest import TEAPOT
from ..splines.test_triangular_tensor import random_triangle
from ...support import assert_same_spline, occ_read_faces, random_curve, random_surface
from .test_rhino_write import trimmed_surface


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.tuples(st.integers(1, 3), st.integers(1, 3)),
       st.booleans(), st.booleans(), st.sampled_from(["mm", "m", "in", "ft"]))
def test_random_surfaces_come_back(tmp_path_factory, seed, degrees, rational, clamped, units):
    rng = np.random.default_rng(seed)
    surfaces = [random_surface(rng, degrees, rational, clamped) for _ in range(2)]
    path = tmp_path_factory.mktemp("wstep") / "model.stp"
    assert step.write(path, surfaces, units) == []
    read, report = step.read(path)
    assert report == [] and len(read) == 2
    for written, back in zip(surfaces, read):
        assert_same_spline(written, back)
        assert back.meta["units"] == units and not getattr(back, "trims", None)


def test_the_teapot_goes_through_step_unchanged_and_what_is_not_written_is_said(tmp_path):
    patches = bpt.read(TEAPOT)
    rng = np.random.default_rng(2)
    extras = [random_curve(rng, 2, True, dim=3), trimmed_surface(rng)]
    path = tmp_path / "teapot.step"
    count, report = cad.write(path, patches + extras, "in")
    assert count == 32
    assert report == [
        "skipped 1 x bspline_curve: a curve: this STEP writer writes faces only (the reader "
        "reads ADVANCED_FACEs)",
        "skipped 1 x bspline_surface: a trimmed surface: this STEP writer writes natural "
        "bounds only (its trims as FACE_BOUNDs are not written yet; IGES and .3dm keep them)"]
    read, report = cad.read(path)
    assert report == [] and len(read) == 32
    for written, back in zip(patches, read):
        assert_same_spline(written, back)
        assert back.meta["units"] == "in"


def test_a_unit_this_writer_does_not_have_is_refused(tmp_path):
    surface = random_surface(np.random.default_rng(3), (2, 2), False)
    with pytest.raises(InputError, match="no unit 'yd'"):
        step.write(tmp_path / "yd.stp", [surface], "yd")
    assert not (tmp_path / "yd.stp").exists()


def test_opencascade_reads_every_face(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.STEPControl import STEPControl_Reader
    rng = np.random.default_rng(4)
    surfaces = bpt.read(TEAPOT) + [random_surface(rng, (2, 3), True, clamped=False),
                                   random_surface(rng, (1, 2), False),
                                   random_triangle(5, 2, True)[0].tensor_patch()]
    path = tmp_path / "for_occ.stp"
    step.write(path, surfaces, "mm")
    faces, valid = occ_read_faces(path, STEPControl_Reader)
    assert faces == len(surfaces) and valid
