"""STEP faces with their trims, on a file OpenCASCADE writes (cadquery-ocp, the bench's
requirement: skipped, saying so, where it is not installed): a teapot patch with a polygon hole
(degree-1 B-spline pcurves) and a curved hole (one closed degree-2 B-spline pcurve), its outer
bound the natural boundary (LINE pcurves). The trimmed area of what step.read makes equals
OpenCASCADE's own face area (BRepGProp) within 1e-6 relative, and the file OpenCASCADE writes
today reads the same as the copy shipped in tests/data (test_step_file.py reads that one on
every machine). A band of a closed cylinder reads its SEAM_CURVE's pcurves on their sides; a
hole a boolean cut by a cylinder makes (OpenCASCADE's approximated pcurves) has OpenCASCADE's
area too."""
import numpy as np
import pytest

from offset_inspector.core.formats import bpt, step

from ...conftest import TEAPOT
from .test_step_file import CURVED_HOLE, POLYGON_HOLE, TRIMMED_STEP, trimmed_area

pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, bench/requirements-bench.txt) "
                                  "writes these tests' STEP files")

from .test_step import occ_area, occ_surface, write_step  # noqa: E402 (needs OCP)


def occ_bspline_2d(points, degree):
    """A clamped 2-D B-spline with uniform interior knots through OpenCASCADE's Geom2d."""
    from OCP.collections import Array1_double, Array1_gp_Pnt2d, Array1_int
    from OCP.Geom2d import Geom2d_BSplineCurve
    from OCP.gp import gp_Pnt2d
    poles = Array1_gp_Pnt2d(1, len(points))
    for index, (x, y) in enumerate(points):
        poles.SetValue(index + 1, gp_Pnt2d(float(x), float(y)))
    inner = len(points) - degree - 1
    values = np.linspace(0.0, 1.0, inner + 2)
    multiplicities = [degree + 1] + [1] * inner + [degree + 1]
    knots, mults = Array1_double(1, len(values)), Array1_int(1, len(values))
    for index, (value, count) in enumerate(zip(values, multiplicities)):
        knots.SetValue(index + 1, float(value))
        mults.SetValue(index + 1, count)
    return Geom2d_BSplineCurve(poles, knots, mults, degree)


def trimmed_face():
    """(face, OpenCASCADE's area of it): teapot patch 5 with the two holes of test_step_file,
    each edge made from its pcurve on the surface (3-D curves built by BRepLib)."""
    from OCP.BRepBuilderAPI import (BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace,
                                    BRepBuilderAPI_MakeWire)
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepLib import BRepLib
    from OCP.GProp import GProp_GProps
    surface = occ_surface(bpt.read(TEAPOT)[5])
    polygon = BRepBuilderAPI_MakeWire()
    for a, b in zip(POLYGON_HOLE, np.roll(POLYGON_HOLE, -1, axis=0)):
        polygon.Add(BRepBuilderAPI_MakeEdge(occ_bspline_2d([a, b], 1), surface).Edge())
    curved = BRepBuilderAPI_MakeWire(
        BRepBuilderAPI_MakeEdge(occ_bspline_2d(CURVED_HOLE, 2), surface).Edge())
    maker = BRepBuilderAPI_MakeFace(surface, 1e-9)
    maker.Add(polygon.Wire())
    maker.Add(curved.Wire())
    face = maker.Face()
    BRepLib.BuildCurves3d_s(face)
    assert BRepCheck_Analyzer(face).IsValid()
    properties = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, properties, 1e-12)
    return face, properties.Mass()


def write_trimmed_file(path):
    """The file of tests/data/trimmed_occ.stp: pcurves written (write.surfacecurve.mode 1)."""
    from OCP.Interface import Interface_Static
    face, area = trimmed_face()
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 1)
    return write_step(path, [face]), area


def test_the_trimmed_area_is_opencascades(tmp_path):
    path, area = write_trimmed_file(tmp_path / "trimmed.stp")
    (surface,), report = step.read(path)
    assert report == [] and len(surface.trims) == 3
    assert trimmed_area(surface) == pytest.approx(area, rel=1e-6)
    # the untrimmed patch's area is far off: the holes count
    assert trimmed_area(surface, untrimmed=True) > area * 1.05
    # the shipped copy holds the same geometry
    (shipped,), _ = step.read(TRIMMED_STEP)
    assert np.array_equal(shipped.points, surface.points)
    for ours, theirs in zip(surface.trims, shipped.trims, strict=True):
        for a, b in zip(ours, theirs, strict=True):
            assert np.array_equal(a.points, b.points) and np.array_equal(a.knots, b.knots)


def test_a_seam_face_takes_the_pcurve_on_its_side(tmp_path):
    """A band of a closed B-spline cylinder (OpenCASCADE's exact conversion, rational): its one
    loop runs along v = 0.5, up the seam at u = 2 pi, back along v = 2.5 and down the seam at
    u = 0; the SEAM_CURVE's two pcurves, each taken where the face is on its left."""
    import math
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_CylindricalSurface, Geom_RectangularTrimmedSurface
    from OCP.GeomConvert import GeomConvert
    from OCP.gp import gp_Ax3
    radius, band = 2.0, (0.5, 2.5)
    cylinder = GeomConvert.SurfaceToBSplineSurface_s(Geom_RectangularTrimmedSurface(
        Geom_CylindricalSurface(gp_Ax3(), radius), 0.0, 2 * math.pi, 0.0, 3.0))
    assert cylinder.IsUClosed()
    face = BRepBuilderAPI_MakeFace(cylinder, 0.0, 2 * math.pi, *band, 1e-9).Face()
    path = write_step(tmp_path / "band.stp", [face])
    assert "SEAM_CURVE" in path.read_text()
    (surface,), report = step.read(path)
    assert report == [] and surface.rational
    (loop,) = surface.trims
    us = sorted(float(c.points[:, 0].mean()) for c in loop if np.ptp(c.points[:, 0]) == 0)
    assert us == pytest.approx([0.0, 2 * math.pi], abs=1e-11)  # the file's 12 digits
    exact = 2 * math.pi * radius * (band[1] - band[0])
    assert trimmed_area(surface) == pytest.approx(exact, rel=1e-10)
    assert trimmed_area(surface) == pytest.approx(occ_area(face), rel=1e-6)


def test_a_hole_cut_by_a_cylinder_has_opencascades_area(tmp_path):
    """A boolean cut (BRepAlgoAPI_Cut) of teapot patch 5 by a cylinder along its normal at
    (0.5, 0.5): the hole's pcurves are OpenCASCADE's own approximations of the intersection."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from .test_step import face
    patch = bpt.read(TEAPOT)[5]
    centre, normal = patch.evaluate([0.5], [0.5])[0], patch.normals([0.5], [0.5])[0][0]
    cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(*(centre - 2 * normal)),
                                               gp_Dir(*normal)), 0.3, 4.0).Shape()
    explorer = TopExp_Explorer(BRepAlgoAPI_Cut(face(occ_surface(patch)), cylinder).Shape(),
                               TopAbs_FACE)
    faces = []
    while explorer.More():
        faces.append(TopoDS.Face(explorer.Current()))
        explorer.Next()
    (cut,) = faces
    (surface,), report = step.read(write_step(tmp_path / "cut.stp", [cut]))
    assert report == [] and len(surface.trims) == 2
    assert trimmed_area(surface) == pytest.approx(occ_area(cut), rel=1e-6)
    assert trimmed_area(surface) < trimmed_area(surface, untrimmed=True)
