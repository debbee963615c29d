"""cad.WRITTEN_UNITS (File > Export's choices) are units every writer has: a surface written in
each through each format reads back in that unit with its metres per unit; cad.scaled is the
same rational geometry, its points scaled and its meta updated (None removing a key), trims
kept."""
import numpy as np
import pytest

from offset_inspector.core.formats import cad

from ...support import assert_same_spline, assert_same_trims, random_surface
from .test_rhino_write import trimmed_surface


@pytest.mark.parametrize("units", sorted(cad.WRITTEN_UNITS))
@pytest.mark.parametrize("suffix", [".igs", ".stp", ".3dm"])
def test_every_writer_has_every_written_unit(tmp_path, units, suffix):
    surface = random_surface(np.random.default_rng(1), (2, 3), True)
    path = tmp_path / f"unit{suffix}"
    assert cad.write(path, [surface], units) == (1, [])
    (back,), _ = cad.read(path)
    assert back.meta["units"] == units
    assert back.meta["unit_scale"] == pytest.approx(cad.WRITTEN_UNITS[units], rel=1e-15)
    assert_same_spline(surface, back)


def test_scaled_is_the_same_geometry_in_other_units():
    surface = trimmed_surface(np.random.default_rng(4))
    surface.meta.update(units="m", scale_to_scene=1.0)
    copy = cad.scaled(surface, 1000.0, units="mm", scale_to_scene=None)
    assert copy.meta == {"units": "mm"} and surface.meta["units"] == "m"
    u, v = np.random.default_rng(5).uniform(0, 1, (2, 50))
    expected = 1000.0 * surface.evaluate(u, v)
    assert np.abs(copy.evaluate(u, v) - expected).max() <= 1e-14 * np.abs(expected).max()
    assert_same_trims(surface, copy)
    assert copy.weights is surface.weights and np.array_equal(surface.points * 1000.0,
                                                              copy.points)
