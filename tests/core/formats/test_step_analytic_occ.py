"""Analytic STEP faces OpenCASCADE writes (cadquery-ocp, the bench's requirement: skipped,
saying so, where it is not installed): the file of tests/data/analytic_occ.stp written again
reads the same as the shipped copy, and every face's trimmed area is OpenCASCADE's own
(BRepGProp) within 1e-9; a cylinder cut by an inclined plane, whose pcurve on the cylinder is
no iso-line, reads with a fitted trim, flagged in meta and in the report, its area
OpenCASCADE's; the same solids written without pcurves (write.surfacecurve.mode 0) read from
their 3-D edges (iso-lines: lines along the axis, circles about it, meridians) with the exact
areas."""
import numpy as np
import pytest

from offset_inspector.core.formats import step

from .test_step_analytic import (ANALYTIC_STEP, EXACT_AREAS, area,
                                  check_points_and_normals)
from .test_step_file import trimmed_area

pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, bench/requirements-bench.txt) "
                                  "writes these tests' STEP files")

from .test_step import occ_area, write_step  # noqa: E402 (needs OCP)


def analytic_solids():
    """A 40 x 30 x 20 box with a hole of radius 6 through it (BRepAlgoAPI_Cut), a cone
    frustum (radii 8 and 3, height 12: a 5-12-13 triangle), a sphere of radius 7, a torus
    (radii 10 and 3), a cone to its apex (radius 4, height 6), a spherical cap (radius 5, from
    the latitude 0.5 to the pole) and a sector of a cylinder (radius 3, height 5, 3 radians),
    apart from each other."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone,
                                 BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere,
                                 BRepPrimAPI_MakeTorus)
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    box = BRepPrimAPI_MakeBox(40.0, 30.0, 20.0).Shape()
    hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(20, 15, -5), gp_Dir(0, 0, 1)), 6.0,
                                    30.0).Shape()
    return [BRepAlgoAPI_Cut(box, hole).Shape(),
            BRepPrimAPI_MakeCone(gp_Ax2(gp_Pnt(70, 0, 0), gp_Dir(0, 0, 1)), 8.0, 3.0,
                                 12.0).Shape(),
            BRepPrimAPI_MakeSphere(gp_Pnt(0, 70, 0), 7.0).Shape(),
            BRepPrimAPI_MakeTorus(gp_Ax2(gp_Pnt(70, 70, 0), gp_Dir(0, 0, 1)), 10.0,
                                  3.0).Shape(),
            BRepPrimAPI_MakeCone(gp_Ax2(gp_Pnt(140, 0, 0), gp_Dir(0, 0, 1)), 4.0, 0.0,
                                 6.0).Shape(),
            BRepPrimAPI_MakeSphere(gp_Pnt(140, 70, 0), 5.0, 0.5, np.pi / 2).Shape(),
            BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 140, 0), gp_Dir(0, 0, 1)), 3.0, 5.0,
                                     3.0).Shape()]


def faces_of(shapes):
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    found = []
    for shape in shapes:
        explorer = TopExp_Explorer(shape, TopAbs_FACE)
        while explorer.More():
            found.append(TopoDS.Face(explorer.Current()))
            explorer.Next()
    return found


def write_analytic_file(path):
    """The file of tests/data/analytic_occ.stp (STEPControl_Writer, AP214, default modes)."""
    return write_step(path, analytic_solids())


def test_the_file_written_today_reads_as_the_shipped_copy_and_areas_are_opencascades(
        tmp_path):
    path = write_analytic_file(tmp_path / "analytic.stp")
    entities, report = step.read(path)
    shipped, _ = step.read(ANALYTIC_STEP)
    assert report == [] and len(entities) == len(shipped) == len(EXACT_AREAS)
    for ours, theirs in zip(entities, shipped, strict=True):
        assert np.array_equal(ours.points, theirs.points)
    areas = sorted(trimmed_area(e) if getattr(e, "trims", None) else
                   trimmed_area(e, untrimmed=True) for e in entities)
    theirs = sorted(occ_area(f) for f in faces_of(analytic_solids()))
    assert np.allclose(areas, theirs, rtol=1e-9, atol=0)


def test_a_pcurve_across_the_angles_is_fitted_and_says_so(tmp_path):
    """A cylinder (radius 5, height 30) cut by the plane z = 10 + 0.5 x: its side face's top
    edge is an ellipse, the pcurve on the cylinder v = 10 + 2.5 cos u, no iso-line."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 5.0,
                                        30.0).Shape()
    slab = BRepPrimAPI_MakeBox(gp_Pnt(-50, -50, 0), 100.0, 100.0, 100.0).Shape()
    tilt = gp_Trsf()
    tilt.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, -1, 0)), float(np.arctan(0.5)))
    tilt_move = gp_Trsf()
    tilt_move.SetTranslation(gp_Vec(0, 0, 10))
    slab = BRepBuilderAPI_Transform(slab, tilt_move.Multiplied(tilt)).Shape()
    cut = BRepAlgoAPI_Cut(cylinder, slab).Shape()
    path = write_step(tmp_path / "slanted.stp", [cut])
    entities, report = step.read(path)
    assert len(entities) == len(faces_of([cut]))
    side = [e for e in entities if e.meta["converted_from"].startswith("CYLINDRICAL")]
    (side,) = side
    assert "trims_fitted" in side.meta
    assert any("trim fitted" in line for line in report)
    areas = sorted(trimmed_area(e) if getattr(e, "trims", None) else
                   trimmed_area(e, untrimmed=True) for e in entities)
    theirs = sorted(occ_area(f) for f in faces_of([cut]))
    assert np.allclose(areas, theirs, rtol=1e-7, atol=0)
    # the exact side area: the integral of 5 (10 + 2.5 cos u) du over a turn = 100 pi
    assert trimmed_area(side) == pytest.approx(100 * np.pi, rel=1e-8)


def test_faces_without_pcurves_read_from_their_edges(tmp_path):
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_Writer
    STEPControl_Writer()  # its first one sets the defaults: the mode is set after it
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 0)  # 3-D edge curves only
    try:
        path = write_analytic_file(tmp_path / "no_pcurves.stp")
    finally:
        Interface_Static.SetIVal_s("write.surfacecurve.mode", 1)  # OpenCASCADE's default
    assert "PCURVE" not in path.read_text()
    entities, report = step.read(path)
    assert report == [] and len(entities) == len(EXACT_AREAS)
    assert np.allclose(sorted(area(e) for e in entities), EXACT_AREAS, rtol=1e-12, atol=0)
    check_points_and_normals(entities)
