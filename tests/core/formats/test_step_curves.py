"""STEP free curves (not a face's bound) read as 3-D BSplineCurves: the wire OpenCASCADE wrote
(tests/data/wire_occ.stp, read on every machine: a GEOMETRIC_CURVE_SET of TRIMMED_CURVEs on
the whole domain of a polynomial cubic B_SPLINE_CURVE_WITH_KNOTS and of the rational complex
form of an exact half circle) gives WIRE_CURVES, the curves OpenCASCADE was given (to its
12 printed digits); through our writer (a GEOMETRIC_CURVE_SET) and back they are the same to
the last bit; a wire body's edges (a CONNECTED_EDGE_SET, in a small file this test writes with
the entity layout of ISO 10303-42) read with their senses, and what is not read (a CIRCLE, a
part of a curve, a point in a GEOMETRIC_SET) is counted in the report."""
import math
import pathlib

import numpy as np
import pytest

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import cad, step, trims
from offset_inspector.core.splines.bspline import BSplineCurve

from ...support import assert_same_spline

WIRE_STEP = pathlib.Path(__file__).resolve().parents[2] / "data" / "wire_occ.stp"
HALF = math.sqrt(0.5)
CENTRE, RADIUS = np.array([2.0, 1.0, 0.0]), 5.0
WIRE_CURVES = [  # what test_step_curves_occ.write_wire_file gives OpenCASCADE
    BSplineCurve(3, [0, 0, 0, 0, 1.5, 1.5, 4, 4, 4, 4],
                 [(0, 0, 0), (1, 2, 0), (3, 1, 1), (4, 3, 2), (6, 0, 1), (7, 1, 0)]),
    BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 2],  # the half circle about CENTRE from its +x end
                 [(7, 1, 0), (7, 6, 0), (2, 6, 0), (-3, 6, 0), (-3, 1, 0)],
                 [1, HALF, 1, HALF, 1])]
PRINTED = 1e-12  # OpenCASCADE prints 12 significant digits (the weight 0.707106781187)


def test_the_wire_opencascade_wrote_reads_as_its_curves():
    assert b"Open CASCADE STEP processor" in WIRE_STEP.read_bytes()[:400]
    curves, report = cad.read(WIRE_STEP)
    assert report == [] and len(curves) == 2
    for given, read in zip(WIRE_CURVES, curves, strict=True):
        assert isinstance(read, BSplineCurve) and read.points.shape[1] == 3
        assert_same_spline(given, read, relative=PRINTED)
        assert read.meta["units"] == "mm" and read.meta["unit_scale"] == 1e-3
        assert read.name == f"step.{read.meta['source_entity'][1:]}"
    t = np.linspace(*curves[1].domain, 201)
    radii = np.linalg.norm(curves[1].evaluate(t) - CENTRE, axis=1)
    assert np.abs(radii - RADIUS).max() <= 10 * PRINTED * RADIUS


def test_our_writer_s_curve_set_comes_back_to_the_last_bit(tmp_path):
    curves, _ = step.read(WIRE_STEP)
    curves[0].name = "spine"
    path = tmp_path / "curves.stp"
    assert step.write(path, curves, "mm") == []
    back, report = step.read(path)
    assert report == [] and [c.name for c in back] == ["spine", curves[1].name]
    for written, read in zip(curves, back, strict=True):
        assert_same_spline(written, read, relative=0.0)
        assert read.meta["units"] == "mm"


def wireframe_text(edge_sense, oriented):
    """A Part 21 text of a wire body (EDGE_BASED_WIREFRAME_SHAPE_REPRESENTATION ->
    EDGE_BASED_WIREFRAME_MODEL -> CONNECTED_EDGE_SET) of one EDGE_CURVE on WIRE_CURVES[0]
    (same_sense `edge_sense`; listed as an ORIENTED_EDGE of orientation `oriented`, or as the
    edge itself when None), and a GEOMETRIC_SET holding a CIRCLE, a TRIMMED_CURVE on part of
    WIRE_CURVES[1] and a point."""
    first, second = WIRE_CURVES
    lines, points = [], {}

    def add(text):
        lines.append(text)
        return f"#{len(lines)}"

    def point(p):
        key = tuple(float(x) for x in p)
        if key not in points:
            points[key] = add(f"CARTESIAN_POINT('',({','.join(cad.real(x) for x in key)}))")
        return points[key]

    def knots(curve):
        values, counts = np.unique(curve.knots, return_counts=True)
        return (f"({','.join(map(str, counts.tolist()))}),"
                f"({','.join(cad.real(v) for v in values.tolist())})")

    net = ",".join(point(p) for p in first.points)
    spline = add(f"B_SPLINE_CURVE_WITH_KNOTS('',3,({net}),.UNSPECIFIED.,.F.,.F.,{knots(first)},"
                 ".UNSPECIFIED.)")
    start, end = (add(f"VERTEX_POINT('',{point(p)})") for p in first.points[[0, -1]])
    if edge_sense == "F":
        start, end = end, start
    edge = add(f"EDGE_CURVE('',{start},{end},{spline},.{edge_sense}.)")
    if oriented is not None:
        edge = add(f"ORIENTED_EDGE('',*,*,{edge},.{oriented}.)")
    edges = add(f"CONNECTED_EDGE_SET('',({edge}))")
    model = add(f"EDGE_BASED_WIREFRAME_MODEL('',({edges}))")
    net = ",".join(point(p) for p in second.points)
    weights = ",".join(cad.real(w) for w in second.weights)
    rational = add(f"( BOUNDED_CURVE() B_SPLINE_CURVE(2,({net}),.UNSPECIFIED.,.F.,.F.) "
                   f"B_SPLINE_CURVE_WITH_KNOTS({knots(second)},.UNSPECIFIED.) CURVE() "
                   f"GEOMETRIC_REPRESENTATION_ITEM() RATIONAL_B_SPLINE_CURVE(({weights})) "
                   "REPRESENTATION_ITEM('arc') )")
    part = add(f"TRIMMED_CURVE('',{rational},(PARAMETER_VALUE(0.5)),(PARAMETER_VALUE(2.)),.T.,"
               ".PARAMETER.)")
    axes = add(f"AXIS2_PLACEMENT_3D('',{point(CENTRE)},$,$)")
    circle = add(f"CIRCLE('',{axes},{cad.real(RADIUS)})")
    lone = point((9.0, 9.0, 9.0))
    curve_set = add(f"GEOMETRIC_SET('',({circle},{part},{lone}))")
    context = add("( GEOMETRIC_REPRESENTATION_CONTEXT(3) REPRESENTATION_CONTEXT('3D','') )")
    add(f"EDGE_BASED_WIREFRAME_SHAPE_REPRESENTATION('',({model}),{context})")
    add(f"GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION('',({curve_set}),{context})")
    body = [f"#{i} = {text};" for i, text in enumerate(lines, start=1)]
    return "\n".join(["ISO-10303-21;", "HEADER;", "ENDSEC;", "DATA;", *body, "ENDSEC;",
                      "END-ISO-10303-21;"]) + "\n"


@pytest.mark.parametrize("edge_sense, oriented", [("T", None), ("F", None), ("T", "F"),
                                                  ("F", "F"), ("F", "T")])
def test_a_wire_body_s_edges_read_with_their_senses_and_the_rest_counted(
        tmp_path, edge_sense, oriented):
    path = tmp_path / "wireframe.stp"
    path.write_text(wireframe_text(edge_sense, oriented))
    (curve,), report = step.read(path)
    backwards = (edge_sense == "F") != (oriented == "F")
    expected = trims.reverse_curve(WIRE_CURVES[0]) if backwards else WIRE_CURVES[0]
    assert_same_spline(expected, curve, relative=0.0)
    assert report == [
        "skipped 1 x CIRCLE: a curve of CIRCLE, not read yet",
        "skipped 1 x TRIMMED_CURVE: a TRIMMED_CURVE on part of its basis curve, not read yet",
        "skipped 1 x an element of a GEOMETRIC_SET: CARTESIAN_POINT, not a curve: not read"]


def test_a_curve_s_knots_not_matching_its_points_is_one_clear_error(tmp_path):
    text = WIRE_STEP.read_text().replace("(4,2,4),(0.,1.5,4.)", "(4,1,4),(0.,1.5,4.)")
    path = tmp_path / "bad.stp"
    path.write_text(text)
    with pytest.raises(InputError, match=r"degree 3 and 6 control points need 10 knots .*"
                                         r"the file gives 9$"):
        step.read(path)
