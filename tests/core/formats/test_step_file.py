"""A STEP file another program wrote, read on every machine (test_step.py writes its files with
OpenCASCADE and is skipped where that is not installed): tests/data/teapot_occ.stp, the Utah
teapot's 32 bicubic Bezier faces as OpenCASCADE 8.0 (cadquery-ocp 8.0.1.1) wrote them, AP214;
they come back with the teapot's own numbers."""
import numpy as np

from offset_inspector.core.formats import bpt, step

from ...conftest import ROOT, TEAPOT

TEAPOT_STEP = ROOT / "tests" / "data" / "teapot_occ.stp"


def test_the_teapot_written_by_opencascade_reads_back_exactly():
    assert b"Open CASCADE STEP processor" in TEAPOT_STEP.read_bytes()[:400]
    patches = bpt.read(TEAPOT)
    back, report = step.read(TEAPOT_STEP)
    assert report == [] and len(back) == len(patches) == 32
    for a, b in zip(patches, back, strict=True):
        assert b.degree == a.degree == (3, 3) and b.weights is None
        assert np.array_equal(a.points, b.points)
        assert all(np.array_equal(x, y) for x, y in zip(a.knots, b.knots))
        assert b.meta["units"] == "mm" and b.meta["unit_scale"] == 1e-3
