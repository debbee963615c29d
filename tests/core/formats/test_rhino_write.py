"""Rhino .3dm files written by core.formats.rhino.write (through rhino3dm) and read back by our
reader: control points, weights and knots equal those written to 1e-12 relative for random
rational and polynomial surfaces and curves (clamped or not: OpenNURBS keeps no end knots),
and for the teapot; trimmed surfaces keep their loops through the 2-D curves of the trims'
layer (rhino3dm cannot build Brep trims), and a loop with a curve missing skips its surface
with a report line; what a .3dm cannot hold is counted in cad.write's report."""
import numpy as np
import pytest
import rhino3dm as r
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt, cad, rhino
from offset_inspector.core.splines.bspline import BSplineCurve
from offset_inspector.core.splines.triangular import (TriangularBezier, TrimPolynomial,
                                                     canonical_indices)

from ...conftest import TEAPOT
from ...support import assert_same_spline, assert_same_trims, random_curve, random_surface


def square_loop(a, b, clockwise=False):
    corners = [(a, a), (b, a), (b, b), (a, b)]
    if clockwise:
        corners = corners[::-1]
    return [BSplineCurve(1, [0, 0, 1, 1], [corners[i], corners[(i + 1) % 4]])
            for i in range(4)]


def trimmed_surface(rng):
    """A random rational surface on [0, 1]^2 trimmed by a square with a rational hole."""
    surface = random_surface(rng, (3, 2), True)
    surface.name = "trimmed"
    arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [(0.4, 0.4), (0.4, 0.6), (0.6, 0.6)],
                       [1.0, 0.6, 1.0])
    surface.trims = [square_loop(0.1, 0.9), [arc, BSplineCurve(1, [0, 0, 1, 1],
                                                               [(0.6, 0.6), (0.4, 0.4)])]]
    return surface


@settings(max_examples=25)
@given(st.integers(0, 2**32 - 1), st.tuples(st.integers(1, 3), st.integers(1, 3)),
       st.booleans(), st.booleans())
def test_random_surfaces_and_curves_come_back(tmp_path_factory, seed, degrees, rational,
                                              clamped):
    rng = np.random.default_rng(seed)
    surface = random_surface(rng, degrees, rational, clamped)
    curve = random_curve(rng, int(rng.integers(1, 4)), rational, clamped, dim=3)
    surface.name, curve.name = "s", "c"
    path = tmp_path_factory.mktemp("w3dm") / "model.3dm"
    rhino.write(path, [surface, curve], "mm")
    (s, c), report = rhino.read(path)
    assert report == [] and (s.name, c.name) == ("s", "c")
    assert s.meta["units"] == "mm"
    for written, read in ((surface, s), (curve, c)):
        assert_same_spline(written, read, end_knots=clamped)
    u, v = rng.uniform(0, 1, (2, 40))
    scale = np.abs(surface.points).max()
    assert np.abs(s.evaluate(u, v) - surface.evaluate(u, v)).max() <= 1e-12 * scale * 10
    assert np.abs(c.evaluate(u) - curve.evaluate(u)).max() <= \
        1e-12 * np.abs(curve.points).max() * 10


def test_trims_come_back_through_the_trims_layer(tmp_path):
    surface = trimmed_surface(np.random.default_rng(3))
    path = tmp_path / "trimmed.3dm"
    notes = rhino.write(path, [surface], None)
    assert len(notes) == 1 and rhino.TRIM_LAYER in notes[0]
    model = r.File3dm.Read(str(path))
    assert model.Strings[rhino.TRIMS_KEY] == rhino.TRIMS_NOTE  # the file says what it holds
    layer = next(i for i in range(len(model.Layers)) if model.Layers[i].Name == rhino.TRIM_LAYER)
    trims = [o for o in model.Objects if o.Attributes.GetUserString(rhino.TRIM_OF_KEY)]
    assert len(trims) == 6 and all(o.Attributes.LayerIndex == layer for o in trims)
    assert str(model.Settings.ModelUnitSystem).endswith("None")
    (read,), report = rhino.read(path)
    assert report == []
    assert_same_spline(surface, read)
    assert_same_trims(surface, read)


def test_a_missing_trim_curve_skips_its_surface_with_a_reason(tmp_path):
    path = tmp_path / "broken.3dm"
    rhino.write(path, [trimmed_surface(np.random.default_rng(4)),
                       random_curve(np.random.default_rng(5), 2, False, dim=3)], "mm")
    model = r.File3dm.Read(str(path))
    victim = next(o for o in model.Objects if o.Attributes.GetUserString(rhino.TRIM_OF_KEY))
    model.Objects.Delete(victim.Attributes.Id)
    model.Write(str(path), 8)
    entities, report = rhino.read(path)
    assert [e.kind for e in entities] == ["bspline_curve"]
    assert any("NurbsSurface with trims" in line and "missing" in line for line in report)


def test_the_teapot_goes_through_3dm_unchanged(tmp_path):
    patches = bpt.read(TEAPOT)
    path = tmp_path / "teapot.3dm"
    count, report = cad.write(path, patches, "in")
    assert count == len(patches) == 32 and report == []
    read, report = cad.read(path)
    assert report == [] and len(read) == 32
    for written, back in zip(patches, read):
        assert_same_spline(written, back)
        assert back.meta["units"] == "in"


def test_cad_write_converts_untrimmed_triangles_and_counts_what_a_3dm_cannot_hold(tmp_path):
    triangle = TriangularBezier(1, canonical_indices(1), np.eye(3), [1.0, 2.0, 0.5], None, "tri")
    trimmed = TriangularBezier(1, canonical_indices(1), np.eye(3), None,
                               [TrimPolynomial.canonical(1, [1.0, -0.5, 1.0])], "trimmed")
    curve = random_curve(np.random.default_rng(6), 2, True, dim=3)
    path = tmp_path / "mixed.3dm"
    count, report = cad.write(path, [trimmed, triangle, trimmed, curve])
    assert count == 2
    assert report == [
        "skipped 2 x triangular_bezier: a trimmed triangular Bezier patch: Rhino .3dm has no "
        "triangular patch entity and its trim (polynomial inequalities on the triangle) no exact"
        " (u, v) curve loops; not converted",
        f"1 untrimmed triangular Bezier patches {cad.TENSOR_NOTE}"]
    (patch, back_curve), _ = rhino.read(path)
    assert_same_spline(triangle.tensor_patch(), patch)
    assert_same_spline(curve, back_curve)
    with pytest.raises(InputError, match="nothing to write as Rhino .3dm"):
        cad.write(tmp_path / "none.3dm", [trimmed])
    assert not (tmp_path / "none.3dm").exists()


def test_entities_in_different_units_are_refused(tmp_path):
    a, b = (random_curve(np.random.default_rng(k), 2, False, dim=3) for k in (7, 8))
    a.meta["units"], b.meta["units"] = "mm", "in"
    with pytest.raises(InputError, match="different units"):
        cad.write(tmp_path / "units.3dm", [a, b])


def test_the_impeller_goes_through_3dm_with_its_trims(tmp_path):
    from pyiges import examples

    from offset_inspector.core.formats import iges
    entities, _ = iges.read(examples.impeller)
    path = tmp_path / "impeller.3dm"
    count, report = cad.write(path, entities)
    assert count == 277 and len(report) == 1 and report[0].startswith("277 trimmed surfaces")
    back, report = rhino.read(path)
    assert report == [] and len(back) == 277
    for written, read in zip(entities, back):
        assert_same_spline(written, read)
        assert_same_trims(written, read)
