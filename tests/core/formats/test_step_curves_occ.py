"""STEP free curves and OpenCASCADE (cadquery-ocp, the bench's requirement: skipped, saying so,
where it is not installed): the wire of tests/data/wire_occ.stp written again today reads the
same as the shipped copy, and OpenCASCADE reads the curves our writer puts in a
GEOMETRIC_CURVE_SET back as its own B-splines (poles, weights, knots to 1e-12)."""
import numpy as np
import pytest

from offset_inspector.core.formats import step

from ...support import assert_same_spline
from .test_step_curves import WIRE_STEP, WIRE_CURVES

pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, bench/requirements-bench.txt) "
                                  "writes and reads these tests' STEP files")


def occ_bspline(curve):
    """The Geom_BSplineCurve of a BSplineCurve (its distinct knots and multiplicities)."""
    from OCP.collections import Array1_double, Array1_gp_Pnt, Array1_int
    from OCP.Geom import Geom_BSplineCurve
    from OCP.gp import gp_Pnt
    poles = Array1_gp_Pnt(1, len(curve.points))
    for index, point in enumerate(curve.points.tolist()):
        poles.SetValue(index + 1, gp_Pnt(*point))
    values, counts = np.unique(curve.knots, return_counts=True)
    knots, multiplicities = Array1_double(1, len(values)), Array1_int(1, len(values))
    for index, (value, count) in enumerate(zip(values.tolist(), counts.tolist())):
        knots.SetValue(index + 1, value)
        multiplicities.SetValue(index + 1, count)
    if curve.weights is None:
        return Geom_BSplineCurve(poles, knots, multiplicities, curve.degree)
    weights = Array1_double(1, len(curve.weights))
    for index, weight in enumerate(curve.weights.tolist()):
        weights.SetValue(index + 1, weight)
    return Geom_BSplineCurve(poles, weights, knots, multiplicities, curve.degree)


def write_wire_file(path):
    """WIRE_CURVES as the two edges of one wire (BRepBuilderAPI_MakeWire), written by
    STEPControl_Writer (AP214, default modes: millimetres): tests/data/wire_occ.stp."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
    edges = [BRepBuilderAPI_MakeEdge(occ_bspline(c)).Edge() for c in WIRE_CURVES]
    wire = BRepBuilderAPI_MakeWire(*edges).Wire()
    writer = STEPControl_Writer()
    writer.Transfer(wire, STEPControl_AsIs)
    assert writer.Write(str(path)) == 1  # IFSelect_RetDone


def test_a_wire_written_today_reads_the_same_as_the_shipped_copy(tmp_path):
    path = tmp_path / "wire.stp"
    write_wire_file(path)
    today, report = step.read(path)
    shipped, _ = step.read(WIRE_STEP)
    assert report == [] and len(today) == len(shipped) == 2
    for a, b in zip(shipped, today, strict=True):
        assert_same_spline(a, b, relative=0.0)


def test_opencascade_reads_the_curves_we_write(tmp_path):
    from OCP.BRep import BRep_Tool
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS
    curves, _ = step.read(WIRE_STEP)
    path = tmp_path / "ours.stp"
    assert step.write(path, curves, "mm") == []
    reader = STEPControl_Reader()
    assert reader.ReadFile(str(path)) == 1
    reader.TransferRoots()
    explorer, found = TopExp_Explorer(reader.OneShape(), TopAbs_EDGE), []
    while explorer.More():
        curve = BRep_Tool.Curve_s(TopoDS.Edge(explorer.Current()), 0.0, 1.0)
        found.append(curve.BasisCurve() if hasattr(curve, "BasisCurve") else curve)
        explorer.Next()
    assert len(found) == len(curves)
    for ours, theirs in zip(curves, found, strict=True):
        poles = np.array([[theirs.Pole(i).X(), theirs.Pole(i).Y(), theirs.Pole(i).Z()]
                          for i in range(1, theirs.NbPoles() + 1)])
        knots = np.repeat([theirs.Knot(i) for i in range(1, theirs.NbKnots() + 1)],
                          [theirs.Multiplicity(i) for i in range(1, theirs.NbKnots() + 1)])
        weights = np.array([theirs.Weight(i) for i in range(1, theirs.NbPoles() + 1)])
        scale = np.abs(ours.points).max()
        assert theirs.Degree() == ours.degree
        assert np.abs(poles - ours.points).max() <= 1e-12 * scale
        assert np.abs(knots - ours.knots).max() <= 1e-12 * np.ptp(ours.knots)
        expected = np.ones(len(poles)) if ours.weights is None else ours.weights
        assert np.abs(weights - expected).max() <= 1e-12
