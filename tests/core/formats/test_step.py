"""STEP files read by core.formats.step, on files written by OpenCASCADE (cadquery-ocp, the
bench's requirement: these tests are skipped, saying so, where it is not installed): the
teapot's 32 Bezier faces and a rational face come back with the numbers OpenCASCADE wrote, a
reversed face with u and v swapped along its normal, a face on a window of its surface with
its trimming rectangle (the area OpenCASCADE's), a face whose file has no pcurves on its
natural bounds with a report line, a box's plane faces read (step_analytic); bad files are
one clear InputError."""
import re

import numpy as np
import pytest

from offset_inspector.core.formats import bpt
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import step, trims

from ...conftest import TEAPOT
from .test_step_file import trimmed_area

pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, bench/requirements-bench.txt) "
                                  "writes these tests' STEP files")


def occ_surface(surface, weights=None):
    from OCP.collections import Array1_double, Array1_int, Array2_double, Array2_gp_Pnt
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt
    nu, nv = surface.shape
    poles, w = Array2_gp_Pnt(1, nu, 1, nv), Array2_double(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*map(float, surface.points[i, j])))
            w.SetValue(i + 1, j + 1, 1.0 if weights is None else float(weights[i, j]))
    arrays = []
    for knots in surface.knots:
        values, counts = np.unique(knots, return_counts=True)
        k, m = Array1_double(1, len(values)), Array1_int(1, len(values))
        for index, (value, count) in enumerate(zip(values, counts)):
            k.SetValue(index + 1, float(value))
            m.SetValue(index + 1, int(count))
        arrays.append((k, m))
    (uk, um), (vk, vm) = arrays
    return Geom_BSplineSurface(poles, w, uk, vk, um, vm, *surface.degree, False, False)


def write_step(path, shapes):
    from OCP.BRep import BRep_Builder
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer
    from OCP.TopoDS import TopoDS_Compound
    compound, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(compound)
    for shape in shapes:
        builder.Add(compound, shape)
    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
    writer.Transfer(compound, STEPControl_AsIs)
    assert str(writer.Write(str(path))).endswith("RetDone")
    return path


def face(surface, *bounds):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    return BRepBuilderAPI_MakeFace(surface, *bounds, 1e-9).Face()


@pytest.fixture(scope="module")
def teapot_file(tmp_path_factory):
    patches = bpt.read(TEAPOT)
    path = tmp_path_factory.mktemp("step") / "teapot.stp"
    return patches, write_step(path, [face(occ_surface(p)) for p in patches])


def test_teapot_through_step_is_unchanged(teapot_file):
    patches, path = teapot_file
    back, report = step.read(path)
    assert report == [] and len(back) == 32
    for a, b in zip(patches, back, strict=True):
        assert b.degree == a.degree and b.weights is None
        assert np.array_equal(a.points, b.points)
        assert all(np.array_equal(x, y) for x, y in zip(a.knots, b.knots))
        assert b.meta["units"] == "mm" and b.meta["unit_scale"] == 1e-3


def occ_area(shape):
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    properties = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, properties, 1e-12)
    return properties.Mass()


def test_rational_reversed_windowed_and_plane_faces(tmp_path):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    patch = bpt.read(TEAPOT)[5]
    weights = np.ones(patch.shape)
    weights[1, 2], weights[2, 1] = 2.5, 0.4
    rational = occ_surface(patch, weights)
    window = face(occ_surface(patch), 0.2, 0.8, 0.1, 0.9)
    shapes = [face(rational), face(occ_surface(patch)).Reversed(), window,
              face(occ_surface(patch), 0.2, 0.8, 0.1, 0.9).Reversed(),
              BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()]
    entities, report = step.read(write_step(tmp_path / "mixed.stp", shapes))
    assert report == []
    first, reversed_face, windowed, reversed_window, *box = entities
    # the box's six PLANE faces (step_analytic): bilinear patches on their natural bounds
    assert len(box) == 6 and all(b.meta["converted_from"].startswith("PLANE") for b in box)
    assert not any(getattr(b, "trims", None) for b in box)
    assert sum(trimmed_area(b, untrimmed=True) for b in box) == pytest.approx(22.0, rel=1e-15)
    assert np.array_equal(first.weights, weights) and np.array_equal(first.points, patch.points)
    # evaluation against OpenCASCADE's own
    u, v = np.meshgrid(np.linspace(0, 1, 7), np.linspace(0, 1, 5))
    ours = first.evaluate(u.ravel(), v.ravel())
    theirs = np.array([[p.X(), p.Y(), p.Z()] for p in
                       (rational.Value(float(a), float(b)) for a, b in zip(u.ravel(), v.ravel()))])
    assert np.allclose(ours, theirs, rtol=0, atol=1e-14 * np.abs(theirs).max())
    # the reversed face: u and v swapped, so its normal is the original one turned over
    assert "same_sense is .F." in reversed_face.meta["orientation"]
    assert np.array_equal(reversed_face.points, patch.points.transpose(1, 0, 2))
    n_original, _, _ = patch.normals(u.ravel(), v.ravel())
    n_reversed, _, _ = reversed_face.normals(v.ravel(), u.ravel())
    assert np.allclose(n_reversed, -n_original, atol=1e-12)
    # the window [0.2, 0.8] x [0.1, 0.9]: its LINE pcurves a trimming rectangle (ends where the
    # lines meet), swapped with u and v on the reversed face; the areas OpenCASCADE's
    for surface, (us, vs) in ((windowed, ((0.2, 0.8), (0.1, 0.9))),
                              (reversed_window, ((0.1, 0.9), (0.2, 0.8)))):
        (loop,) = surface.trims
        corners = {tuple(c.points[0]) for c in loop}
        assert corners == {(a, b) for a in us for b in vs}
        assert trims.signed_area(loop) == pytest.approx(0.48, rel=1e-14)
        assert trimmed_area(surface) == pytest.approx(occ_area(window), rel=1e-6)


def test_a_bound_without_pcurves_leaves_natural_bounds_and_says_so(tmp_path):
    from OCP.Interface import Interface_Static
    window = face(occ_surface(bpt.read(TEAPOT)[5]), 0.2, 0.8, 0.1, 0.9)
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 0)  # 3-D edge curves only
    try:
        path = write_step(tmp_path / "no_pcurves.stp", [window])
    finally:
        Interface_Static.SetIVal_s("write.surfacecurve.mode", 1)  # OpenCASCADE's default
    (surface,), report = step.read(path)
    assert "PCURVE" not in path.read_text()
    assert report == ["read 1 x ADVANCED_FACE on its natural bounds, its trims not read: an "
                      "edge on a B_SPLINE_CURVE_WITH_KNOTS without a PCURVE"]
    assert not getattr(surface, "trims", None)


def edited(path, tmp_path, old, new):
    """The file with the first match of the pattern `old` replaced by `new`."""
    text = path.read_text()
    changed = re.sub(old, new, text, count=1)
    assert changed != text
    target = tmp_path / "edited.stp"
    target.write_text(changed)
    return target


def test_bad_files_are_one_clear_error(teapot_file, tmp_path):
    _, path = teapot_file
    text = path.read_text()
    cut = tmp_path / "cut.stp"
    cut.write_text(text[:len(text) // 2])
    with pytest.raises(InputError, match=r"cut\.stp: the file is truncated"):
        step.read(cut)
    with pytest.raises(InputError, match=r"edited\.stp: #\d+: parameters must be separated"):
        step.read(edited(path, tmp_path, r"CARTESIAN_POINT\('',\(1\.4,0\.,2\.4\)\)",
                         "CARTESIAN_POINT('',(1.4 0.,2.4))"))
    with pytest.raises(InputError, match=r"degree 3 and 4 control points in u need 8 knots "
                                         r"\(with multiplicities\), the file gives 7"):
        step.read(edited(path, tmp_path, r"\.F\.,\.F\.,\.F\.,\(4,4\),\(4,4\)",
                         ".F.,.F.,.F.,(4,3),(4,4)"))
    with pytest.raises(InputError, match=r"refers to #999999, which is not in the file"):
        step.read(edited(path, tmp_path, r"ADVANCED_FACE\('',\((#\d+)\),#\d+,",
                         r"ADVANCED_FACE('',(\1),#999999,"))
    (tmp_path / "mesh.stp").write_text("solid cube\nendsolid\n")
    with pytest.raises(InputError, match=r"mesh\.stp: not a STEP file"):
        step.read(tmp_path / "mesh.stp")
