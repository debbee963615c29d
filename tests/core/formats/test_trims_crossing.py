"""Crossing trimming loops are refused where loops are READ (formats.trims.check_loops, which
every reader calls through trims.prepare and the exchange format calls too), not only when
meshed: a hole across the outer loop, a loop crossing itself, for all positions and sizes; a
hole well inside passes. The IGES, .3dm and STEP readers skip such a face with the reason,
counted in their report (IGES and .3dm files written by our writers, STEP by OpenCASCADE)."""
import numpy as np
import pytest
from hypothesis import assume, given, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import exchange, iges, trims
from offset_inspector.core.splines.bspline import BSplineCurve

from ...support import random_surface
from .test_rhino_write import square_loop


def polygon_loop(corners):
    corners = np.asarray(corners, float)
    return [BSplineCurve(1, [0, 0, 1, 1], [a, b]) for a, b in
            zip(corners, np.roll(corners, -1, axis=0))]


def circle_hole(centre, radius, count=24):
    """A clockwise polygon of `count` points on the circle."""
    angles = -np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return polygon_loop(np.asarray(centre) + radius * np.column_stack([np.cos(angles),
                                                                      np.sin(angles)]))


def surface_with(*loops, seed=0):
    surface = random_surface(np.random.default_rng(seed), (3, 2), False)  # on [0, 1]^2
    surface.name = "face"
    surface.trims = [square_loop(0.1, 0.9), *loops]
    return surface


@given(st.floats(0.15, 0.85), st.floats(0.15, 0.85), st.floats(0.02, 0.3))
def test_a_hole_crossing_the_outer_loop_is_refused_and_one_inside_passes(x, y, radius):
    assume(min(x, 1 - x, y, 1 - y) > radius + 1e-3)  # inside the domain [0, 1]^2
    surface = surface_with(circle_hole((x, y), radius))
    clearance = min(x - 0.1, 0.9 - x, y - 0.1, 0.9 - y)  # from the centre to the outer square
    inscribed = radius * np.cos(np.pi / 24)  # the polygon's nearest approach to its centre
    if clearance > radius + 1e-6:
        trims.check_loops(surface, surface.trims)
    elif clearance < inscribed - 1e-6:
        with pytest.raises(InputError, match=r"face: trimming loop 0 \(outer\) crosses or "
                                             r"touches trimming loop 1 \(hole\)"):
            trims.check_loops(surface, surface.trims)


@given(st.floats(0.05, 0.35), st.floats(0.05, 0.35), st.booleans())
def test_a_loop_crossing_itself_is_refused(width, height, curved):
    """A bow tie about (0.5, 0.5): its two diagonals cross at the centre."""
    bow = [(0.5 - width, 0.5 - height), (0.5 + width, 0.5 + height),
           (0.5 + width, 0.5 - height), (0.5 - width, 0.5 + height)]
    loop = polygon_loop(bow)
    if curved:  # one curve of degree 2 through the corners' polygon instead
        loop = [BSplineCurve(2, [0, 0, 0, 1, 2, 3, 3, 3], [*bow, bow[0]])]
    surface = surface_with(loop)
    with pytest.raises(InputError, match=r"trimming loop 1 \(hole\) crosses or touches itself"):
        trims.check_loops(surface, surface.trims)


def test_the_exchange_format_refuses_crossing_loops_when_read():
    text = exchange.dumps([surface_with(circle_hole((0.12, 0.5), 0.1))])
    with pytest.raises(InputError, match="crosses"):
        exchange.loads(text)


def test_iges_and_3dm_readers_skip_a_face_whose_loops_cross(tmp_path):
    rhino = pytest.importorskip("offset_inspector.core.formats.rhino")
    pytest.importorskip("rhino3dm")
    good, crossing = surface_with(circle_hole((0.5, 0.5), 0.2)), surface_with(
        circle_hole((0.12, 0.5), 0.1), seed=1)
    for module, suffix in ((iges, "igs"), (rhino, "3dm")):
        path = tmp_path / f"model.{suffix}"
        module.write(path, [good, crossing], "mm")
        entities, report = module.read(path)
        assert len(entities) == 1 and len(entities[0].trims) == 2
        assert len(report) == 1 and report[0].startswith("skipped 1 x ")
        assert report[0].endswith("trimming loop 0 (outer) crosses or touches trimming loop 1 "
                                 "(hole)")


def test_step_reader_skips_a_face_whose_hole_crosses_itself(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp) writes this test's STEP file")
    from OCP.BRepBuilderAPI import (BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace,
                                    BRepBuilderAPI_MakeWire)
    from OCP.BRepLib import BRepLib
    from offset_inspector.core.formats import bpt, step
    from ...conftest import TEAPOT
    from .test_step import occ_surface, write_step
    from .test_step_trims import occ_bspline_2d
    surface = occ_surface(bpt.read(TEAPOT)[5])
    bow = [(0.3, 0.3), (0.7, 0.7), (0.7, 0.3), (0.3, 0.7)]
    wire = BRepBuilderAPI_MakeWire()
    for a, b in zip(bow, bow[1:] + bow[:1]):
        wire.Add(BRepBuilderAPI_MakeEdge(occ_bspline_2d([a, b], 1), surface).Edge())
    maker = BRepBuilderAPI_MakeFace(surface, 1e-9)
    maker.Add(wire.Wire())
    face = maker.Face()
    BRepLib.BuildCurves3d_s(face)
    entities, report = step.read(write_step(tmp_path / "bow.stp", [face]))
    assert entities == []
    assert report == ["skipped 1 x ADVANCED_FACE: trimming loop 1 (hole) crosses or touches itself"]
