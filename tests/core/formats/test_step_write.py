"""STEP AP214 files written by core.formats.step.write and read back by our Part 21 reader:
B_SPLINE_SURFACE_WITH_KNOTS faces (the rational complex form too) on their natural bounds
come back with the same control points, weights and knots (1e-12 relative) for random
surfaces (clamped or not) and the teapot, in the file's unit; trimmed surfaces (random ones,
and the teapot patch with a polygon and a curved hole) come back with the same loops, their
edges' 3-D curves the surface along the pcurves (an edge whose exact 3-D curve would be above
degree 25: its pcurve alone); what this writer does not take (curves) is counted by cad.write;
OpenCASCADE, when installed, reads every face into a valid shape (the impeller's 247 trimmed
faces too), and the trimmed faces' areas are ours (1e-9 relative)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt, cad, step, trims

from offset_inspector.core.formats.iges import boundary_loop
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface

from ...conftest import TEAPOT
from ..splines.test_triangular_tensor import random_triangle
from ...support import (assert_same_spline, assert_same_trims, occ_read_faces, random_curve,
                        random_surface)
from .test_rhino_write import trimmed_surface
from .test_step_file import CURVED_HOLE, POLYGON_HOLE, trimmed_area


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
    """The teapot's faces, a trimmed face and a 3-D rational curve (a GEOMETRIC_CURVE_SET)
    come back exactly (faces first, then the free curves, its name kept); a 2-D curve is not
    written, and the report says so."""
    patches = bpt.read(TEAPOT)
    rng = np.random.default_rng(2)
    curve = random_curve(rng, 2, True, dim=3)
    curve.name = "a free 'curve'"
    extras = [curve, random_curve(rng, 2, True, dim=2), trimmed_surface(rng)]
    path = tmp_path / "teapot.step"
    count, report = cad.write(path, patches + extras, "in")
    assert count == 34
    assert report == [
        "skipped 1 x bspline_curve: a curve of 2-D points (a free STEP curve is 3-D: trims "
        "are written with their faces)"]
    read, report = cad.read(path)
    assert report == [] and len(read) == 34
    for written, back in zip(patches + extras[2:] + extras[:1], read, strict=True):
        assert_same_spline(written, back)
        assert_same_trims(written, back)
        assert back.meta["units"] == "in"
    assert read[-1].name == curve.name


def teapot_with_holes():
    """Teapot patch 5 trimmed by its natural boundary, a polygon hole (degree-1 curves) and a
    curved hole (one closed degree-2 curve): the face test_step_file reads from OpenCASCADE."""
    surface = bpt.read(TEAPOT)[5]
    polygon = [BSplineCurve(1, [0, 0, 1, 1], [a, b])
               for a, b in zip(POLYGON_HOLE, np.roll(POLYGON_HOLE, -1, axis=0))]
    n = len(CURVED_HOLE)
    curved = BSplineCurve(2, np.r_[0, 0, np.linspace(0, 1, n - 1), 1, 1], CURVED_HOLE)
    surface.trims, surface.meta["trim_gap"] = trims.prepare(
        surface, [boundary_loop(surface.domain), polygon, [curved]])
    return surface


def assert_edges_on_the_surface(path, surface):
    """Every SURFACE_CURVE's 3-D curve is the surface along its pcurve (1e-12 of the size)."""
    model = step._Model(step.parse(path.read_text(), str(path)), str(path))
    size = np.abs(surface.points).max()
    checked = 0
    for parts in model.instances.values():
        if "SURFACE_CURVE" not in parts:
            continue
        _, space, (pcurve,), _ = parts["SURFACE_CURVE"]
        representation = model.get(model.get(pcurve)["PCURVE"][2])["DEFINITIONAL_REPRESENTATION"]
        curve = model.curve_2d(representation[1][0], "test")
        if not isinstance(curve, BSplineCurve):
            continue  # a LINE of the natural boundary
        parts_3d = model.get(space)
        knots_part = parts_3d["B_SPLINE_CURVE_WITH_KNOTS"]
        degree, net = (parts_3d.get("B_SPLINE_CURVE") or knots_part[1:])[:2]
        mult, values = knots_part[:2] if "B_SPLINE_CURVE" in parts_3d else knots_part[6:8]
        weights = parts_3d.get("RATIONAL_B_SPLINE_CURVE", [None])[0]
        edge = BSplineCurve(int(degree), np.repeat(values, mult),
                            [model.point(r, "test") for r in net], weights)
        t = np.linspace(*curve.domain, 101)
        uv = curve.evaluate(t)
        error = np.abs(edge.evaluate(t) - surface.evaluate(uv[:, 0], uv[:, 1])).max()
        assert error <= 1e-12 * size
        assert edge.degree == curve.degree * sum(surface.degree)
        checked += 1
    return checked


def test_a_teapot_patch_with_holes_comes_back_with_its_loops(tmp_path):
    surface = teapot_with_holes()
    path = tmp_path / "holes.stp"
    assert step.write(path, [surface], "mm") == []
    (back,), report = step.read(path)
    assert report == []
    assert_same_spline(surface, back)
    assert_same_trims(surface, back)
    assert trimmed_area(back) == pytest.approx(trimmed_area(surface), rel=1e-12)
    assert assert_edges_on_the_surface(path, surface) == 4 + 5 + 1
    # written again (under the same names), the file is the same but for its time stamp
    again = tmp_path / "again" / "holes.stp"
    again.parent.mkdir()
    back.name = surface.name
    step.write(again, [back], "mm")
    strip = [line for line in path.read_text().splitlines() if not line.startswith("FILE_NAME")]
    assert strip == [line for line in again.read_text().splitlines()
                     if not line.startswith("FILE_NAME")]


@settings(max_examples=20)
@given(st.integers(0, 2**32 - 1))
def test_random_trimmed_surfaces_come_back(tmp_path_factory, seed):
    surface = trimmed_surface(np.random.default_rng(seed))
    surface.trims, _ = trims.prepare(surface, surface.trims)
    path = tmp_path_factory.mktemp("tstep") / "trimmed.stp"
    step.write(path, [surface], "m")
    (back,), report = step.read(path)
    assert report == []
    assert_same_spline(surface, back)
    assert_same_trims(surface, back)
    assert assert_edges_on_the_surface(path, surface) == 6


def test_opencascade_reads_the_trimmed_face_with_our_area(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.STEPControl import STEPControl_Reader
    from .test_step import occ_area
    surface = teapot_with_holes()
    path = tmp_path / "holes.stp"
    step.write(path, [surface], "mm")
    assert occ_read_faces(path, STEPControl_Reader) == (1, True)
    reader = STEPControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    area = occ_area(reader.OneShape())
    assert area == pytest.approx(trimmed_area(surface), rel=1e-9)
    assert area < 0.95 * trimmed_area(surface, untrimmed=True)  # the holes count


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


@pytest.fixture(scope="module")
def impeller_step(tmp_path_factory):
    """pyiges's impeller read by our IGES reader and written as STEP: (entities, path)."""
    from pyiges import examples

    from offset_inspector.core.formats import iges
    entities, _ = iges.read(examples.impeller)
    path = tmp_path_factory.mktemp("impeller") / "impeller.stp"
    assert cad.write(path, entities) == (277, [])
    return entities, path


def test_the_impeller_goes_through_step_with_its_trims(impeller_step):
    """All 277 trimmed faces of pyiges's impeller: the same surfaces and loops, but a face
    whose one loop runs along its domain's boundary (its natural bounds, the same region),
    which the reader reads untrimmed (87 of them; the 30 on surfaces of revolution keep their
    loops)."""
    entities, path = impeller_step
    back, report = step.read(path)
    assert report == [] and len(back) == 277
    natural = 0
    for written, read in zip(entities, back):
        assert_same_spline(written, read)
        if len(written.trims) == 1 and not getattr(read, "trims", None):
            (loop,) = written.trims
            (u0, u1), (v0, v1) = written.domain
            tolerance = 1e-6 * max(u1 - u0, v1 - v0)
            assert all(min(abs(c.points[:, 0] - u).max() for u in (u0, u1)) <= tolerance
                       or min(abs(c.points[:, 1] - v).max() for v in (v0, v1)) <= tolerance
                       for c in loop)
            natural += 1
        else:
            assert_same_trims(written, read)
    assert natural == 87  # of the 277 faces


def test_opencascade_reads_the_impeller_s_trimmed_faces(impeller_step):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.STEPControl import STEPControl_Reader
    assert occ_read_faces(impeller_step[1], STEPControl_Reader) == (277, True)


def degree_five_inside_a_cubic_loop():
    """A degree (5, 5) patch trimmed to the inside of one closed cubic: its exact 3-D curve of
    degree 3 (5 + 5) = 30, above step.MAX_CURVE_DEGREE."""
    from offset_inspector.core.splines import knot_ops
    u, v = np.meshgrid(np.linspace(0, 1, 6), np.linspace(0, 1, 6), indexing="ij")
    surface = BSplineSurface((5, 5), [np.r_[np.zeros(6), np.ones(6)]] * 2,
                             np.stack([u, v, 0.1 * np.sin(3 * u) * np.cos(2 * v)], axis=-1))
    angles = np.linspace(0, 2 * np.pi, 8)[:-1]
    ring = np.c_[0.5 + 0.3 * np.cos(angles), 0.5 + 0.3 * np.sin(angles)]
    ring = np.r_[ring, ring[:3]]  # closed: a periodic cubic, then clamped (exact)
    n = len(ring)
    loop = knot_ops.clamp(BSplineCurve(3, (np.arange(n + 4) - 3.0) / (n - 3), ring))
    surface.trims, _ = trims.prepare(surface, [[loop]])
    return surface


def test_an_edge_above_the_highest_degree_is_its_pcurve_alone(tmp_path):
    surface = degree_five_inside_a_cubic_loop()
    path = tmp_path / "degree30.stp"
    step.write(path, [surface], "mm")
    text = path.read_text()
    assert "SURFACE_CURVE" not in text and "EDGE_CURVE" in text
    (back,), report = step.read(path)
    assert report == []
    assert_same_spline(surface, back)
    assert_same_trims(surface, back)


def test_opencascade_reads_a_face_bounded_by_pcurves_alone_with_our_area(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.STEPControl import STEPControl_Reader
    from .test_step import occ_area
    surface = degree_five_inside_a_cubic_loop()
    path = tmp_path / "degree30.stp"
    step.write(path, [surface], "mm")
    assert occ_read_faces(path, STEPControl_Reader) == (1, True)
    reader = STEPControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    assert occ_area(reader.OneShape()) == pytest.approx(trimmed_area(surface), rel=1e-9)
