"""IGES 120 (surface of revolution) and 122 (tabulated cylinder) on files OpenCASCADE writes
(IGESControl_Writer in face mode, write.iges.brep.mode 0; skipped, saying so, where
cadquery-ocp is not installed). BRepPrimAPI_MakeRevol's face of a B-spline generatrix, a 144
on a 120 with a 126 generatrix, reads as the exact rational revolution
(core.splines.revolution), its points at the generatrix's distance from the axis for every
angle, its trimmed area OpenCASCADE's own (BRepGProp on OpenCASCADE's reading of the same
file) within 1e-9; a circular arc's revolution (a 100 generatrix, its angles in the 144's
loops a whole turn from the arc's own) too; a B-spline's prism (a 122 whose loops run over
[0, 1] across the directrix's knots [2, 5]) with its exact area (OpenCASCADE's own is 3e-7
off: its integration's tolerance). The impeller's 30 surfaces of revolution (test_iges.py)
are read on every machine."""
import numpy as np
import pytest

from offset_inspector.core.formats import iges

from .test_step_file import trimmed_area

SWEEP = 5.0  # radians: not a whole turn
PROFILE = [(3.0, 0.0), (4.0, 1.0), (3.5, 2.0), (5.0, 3.0), (4.0, 4.0)]  # (x, z) in y = 0


def write_face_mode(shape, path):
    """OpenCASCADE's IGES writer in face mode (write.iges.brep.mode 0: each face its own
    surface entity, not a 186 B-rep), millimetres."""
    from OCP.IGESControl import IGESControl_Writer
    from OCP.Interface import Interface_Static
    Interface_Static.SetIVal_s("write.iges.brep.mode", 0)
    writer = IGESControl_Writer("MM", 0)
    writer.AddShape(shape)
    writer.ComputeModel()
    assert writer.Write(str(path))


def write_revolution(path):
    """The face the B-spline through PROFILE sweeps turning about the z axis by SWEEP, as
    IGES entities (not a B-rep), and OpenCASCADE's area of the file read back."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeRevol
    from OCP.collections import Array1_gp_Pnt
    from OCP.GeomAPI import GeomAPI_PointsToBSpline
    from OCP.GProp import GProp_GProps
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt
    from OCP.IGESControl import IGESControl_Reader
    points = Array1_gp_Pnt(1, len(PROFILE))
    for index, (x, z) in enumerate(PROFILE):
        points.SetValue(index + 1, gp_Pnt(x, 0.0, z))
    edge = BRepBuilderAPI_MakeEdge(GeomAPI_PointsToBSpline(points).Curve()).Edge()
    shape = BRepPrimAPI_MakeRevol(edge, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), SWEEP).Shape()
    write_face_mode(shape, path)
    reader = IGESControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    properties = GProp_GProps()
    BRepGProp.SurfaceProperties_s(reader.OneShape(), properties, 1e-12)
    return path, properties.Mass()


def test_opencascade_s_surface_of_revolution_reads_exactly(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    path, area = write_revolution(tmp_path / "revolution.igs")
    kinds = [line[:8].strip() for line in path.read_text().splitlines()
             if line[72:73] == "D"][::2]
    assert "120" in kinds and "128" not in kinds  # a surface of revolution, no B-spline one
    (surface,), report = iges.read(path)
    assert report == [] and surface.rational and surface.trims
    # OpenCASCADE writes the axis downwards (0, 0, 0) -> (0, 0, -1) and the angles as
    # [2 pi - SWEEP, 2 pi] to 10 digits: the same face, turned the other way round
    (u0, u1), (v0, v1) = surface.domain
    assert u1 - u0 == pytest.approx(SWEEP, abs=1e-9)
    assert trimmed_area(surface) == pytest.approx(area, rel=1e-9)
    # every iso-v row: one distance from the z axis and one height, the generatrix's
    u, v = np.meshgrid(np.linspace(u0, u1, 41), np.linspace(v0, v1, 23), indexing="ij")
    points = surface.evaluate(u.ravel(), v.ravel()).reshape(41, 23, 3)
    radius, height = np.hypot(points[..., 0], points[..., 1]), points[..., 2]
    assert np.ptp(radius, axis=0).max() <= 1e-12 * 10 and np.ptp(height, axis=0).max() <= 1e-12
    ends = np.c_[radius[0, [0, -1]], height[0, [0, -1]]]
    assert np.allclose(ends, [PROFILE[0], PROFILE[-1]], atol=1e-9)
    # the rows' angles about z: the arc's (parameter_angle) about the file's axis, so
    # -angle - parameter_angle(u) is one constant, and the face covers [0, SWEEP] about +z
    from offset_inspector.core.splines.revolution import parameter_angle
    angles = np.arctan2(points[..., 1], points[..., 0])
    turned = -angles - parameter_angle(u, u0, u1 - u0)
    assert np.abs(np.angle(np.exp(1j * (turned - turned[0, 0])))).max() <= 1e-12
    about_z = np.mod(angles[:, 0] + 1e-9, 2 * np.pi) - 1e-9
    assert about_z.min() == pytest.approx(0.0, abs=1e-9)
    assert about_z.max() == pytest.approx(SWEEP, abs=1e-9)


def test_an_arc_s_revolution_reads_with_its_angles_a_turn_away(tmp_path):
    """An arc of radius 2 about (6, 0, 1) in the plane y = 0, from 0.3 to 2.5 radians, turned
    by 4 radians about z: OpenCASCADE writes the 100 generatrix with its 124 and the loops'
    arc angles 2 pi from the arc's own range; the area is OpenCASCADE's, and the exact one."""
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepGProp import BRepGProp
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeRevol
    from OCP.GC import GC_MakeArcOfCircle
    from OCP.GProp import GProp_GProps
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Circ, gp_Dir, gp_Pnt
    from OCP.IGESControl import IGESControl_Reader
    circle = gp_Circ(gp_Ax2(gp_Pnt(6, 0, 1), gp_Dir(0, -1, 0)), 2.0)
    edge = BRepBuilderAPI_MakeEdge(GC_MakeArcOfCircle(circle, 0.3, 2.5, True).Value()).Edge()
    shape = BRepPrimAPI_MakeRevol(edge, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 4.0).Shape()
    path = tmp_path / "arc_revolution.igs"
    write_face_mode(shape, path)
    reader = IGESControl_Reader()
    reader.ReadFile(str(path))
    reader.TransferRoots()
    properties = GProp_GProps()
    BRepGProp.SurfaceProperties_s(reader.OneShape(), properties, 1e-12)
    (surface,), report = iges.read(path)
    assert report == [] and surface.trims
    assert trimmed_area(surface) == pytest.approx(properties.Mass(), rel=1e-9)
    # the circle's axes: x = -z, y = +x, so its point at t is 6 + 2 sin t from the z axis, and
    # the area is 4 * integral of 2 (6 + 2 sin t) dt over [0.3, 2.5]
    assert circle.XAxis().Direction().Coord() == pytest.approx((0, 0, -1))
    assert circle.YAxis().Direction().Coord() == pytest.approx((1, 0, 0))
    exact = 4 * 2 * (6 * 2.2 + 2 * (np.cos(0.3) - np.cos(2.5)))
    assert trimmed_area(surface) == pytest.approx(exact, rel=1e-9)


def test_a_prism_reads_as_its_tabulated_cylinder(tmp_path):
    """The cubic Bezier (0, 0), (1, 2), (3, 1), (4, 3) on the knots [2, 5] swept by (0, 1, 5):
    its area the integral of |C' x (0, 1, 5)| = sqrt(26 x'^2 + 25 y'^2), by composite Gauss
    quadrature (2000 pieces of 20 nodes); every point the curve's moved along the sweep."""
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
    from OCP.collections import Array1_double, Array1_gp_Pnt, Array1_int
    from OCP.Geom import Geom_BSplineCurve
    from OCP.gp import gp_Pnt, gp_Vec
    bezier = np.array([(0.0, 0.0), (1.0, 2.0), (3.0, 1.0), (4.0, 3.0)])
    poles = Array1_gp_Pnt(1, 4)
    for index, (x, y) in enumerate(bezier):
        poles.SetValue(index + 1, gp_Pnt(x, y, 0.0))
    knots, counts = Array1_double(1, 2), Array1_int(1, 2)
    for index, (knot, count) in enumerate(((2.0, 4), (5.0, 4))):
        knots.SetValue(index + 1, knot)
        counts.SetValue(index + 1, count)
    edge = BRepBuilderAPI_MakeEdge(Geom_BSplineCurve(poles, knots, counts, 3)).Edge()
    shape = BRepPrimAPI_MakePrism(edge, gp_Vec(0, 1, 5)).Shape()
    path = tmp_path / "prism.igs"
    write_face_mode(shape, path)
    kinds = [line[:8].strip() for line in path.read_text().splitlines() if line[72:73] == "D"]
    assert "122" in kinds[::2] and "128" not in kinds[::2]
    (surface,), report = iges.read(path)
    assert report == [] and surface.trims and surface.degree == (3, 1)
    x, w = np.polynomial.legendre.leggauss(20)
    cuts = np.linspace(0.0, 1.0, 2001)
    s = (0.5 * (cuts[:-1, None] + cuts[1:, None]) + 0.5 * np.diff(cuts)[:, None] * x).ravel()
    weights = (0.5 * np.diff(cuts)[:, None] * w).ravel()
    basis = np.stack([(1 - s) ** 2, 2 * s * (1 - s), s ** 2], axis=1)
    tangent = basis @ (3 * np.diff(bezier, axis=0))
    exact = float(np.sum(weights * np.sqrt(26 * tangent[:, 0] ** 2 + 25 * tangent[:, 1] ** 2)))
    assert trimmed_area(surface) == pytest.approx(exact, rel=1e-11)
    # the points: the curve at t, moved by v times the sweep (either end the directrix)
    (u0, u1), (v0, v1) = surface.domain
    u, v = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, 17), np.linspace(v0, v1, 5)))
    points = surface.evaluate(u, v)
    ends = surface.evaluate(u, np.full_like(u, v0)), surface.evaluate(u, np.full_like(u, v1))
    sweep = ends[1] - ends[0]
    assert np.allclose(sweep, sweep[0], atol=1e-12)
    assert np.allclose(np.abs(sweep[0]), (0.0, 1.0, 5.0), atol=1e-12)
    assert np.allclose(points, ends[0] + ((v - v0) / (v1 - v0))[:, None] * sweep, atol=1e-12)


def test_a_box_with_a_hole_reads_its_planes_from_their_edges(tmp_path):
    """A 4 x 3 x 2 box less a cylinder of radius 1 through it, in face mode: OpenCASCADE writes
    each plane as a 144 on a 108 whose 142s have model-space curves only (and groups the faces
    in a 402, so they are logically dependent entities); each plane reads as the patch of the
    rectangle bounding its loops, the loops its edges in the plane's axes (the hole an exact
    arc), the normals out of the solid, the areas exact."""
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, the bench requirements) is "
                                      "not installed")
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(2, 1.5, -1), gp_Dir(0, 0, 1)), 1.0, 4.0)
    shape = BRepAlgoAPI_Cut(BRepPrimAPI_MakeBox(4.0, 3.0, 2.0).Shape(), hole.Shape()).Shape()
    path = tmp_path / "box.igs"
    write_face_mode(shape, path)
    kinds = [line[:8].strip() for line in path.read_text().splitlines() if line[72:73] == "D"]
    assert kinds[::2].count("108") == 6
    entities, report = iges.read(path)
    assert len(entities) == 7, report
    areas = sorted(trimmed_area(e) if getattr(e, "trims", None) else
                   trimmed_area(e, untrimmed=True) for e in entities)
    exact = sorted([6.0, 6.0, 8.0, 8.0, 12 - np.pi, 12 - np.pi, 4 * np.pi])
    assert np.allclose(areas, exact, rtol=1e-9, atol=0)
    planes = [e for e in entities if e.degree == (1, 1)]
    assert len(planes) == 6 and sum(bool(getattr(e, "trims", None)) for e in planes) == 2
    for plane in planes:
        (u0, u1), (v0, v1) = plane.domain
        u, v = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, 5), np.linspace(v0, v1, 5)))
        normals, _, _ = plane.normals(u, v)
        outward = np.einsum("ij,ij->i", normals, plane.evaluate(u, v) - (2.0, 1.5, 1.0))
        assert np.all(outward > 0)
