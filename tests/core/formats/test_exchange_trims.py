"""Exchange format version 2: trimming loops per surface in (u, v), exact round trips; version 1
files still read; loops that are open, outside the domain or malformed are refused."""
import json

import numpy as np
import pytest

from offset_inspector.core.formats import exchange
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import trims


def square_surface():
    knots = [0, 0, 0, 1, 2, 2, 2]
    u, v = np.meshgrid(np.linspace(0, 2, 4), np.linspace(0, 2, 4), indexing="ij")
    points = np.stack([u, v, 0.1 * u * v], axis=-1)
    return BSplineSurface((2, 2), (knots, knots), points, name="plate")


def circle(center, radius):
    """A full circle as four exact rational quadratic arcs, counter-clockwise."""
    s = np.sqrt(0.5)
    unit = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1],
                     [1, 0]], dtype=float)
    knots = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    return BSplineCurve(2, knots, center + radius * unit, [1, s, 1, s, 1, s, 1, s, 1], "c")


def line(a, b):
    return BSplineCurve(1, [0, 0, 1, 1], [a, b], name="l")


def trimmed():
    surface = square_surface()
    corners = [(0.1, 0.1), (1.9, 0.1), (1.9, 1.9), (0.1, 1.9)]
    outer = [line(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    surface.trims = trims.orient([outer, [circle(np.array([1.0, 1.0]), 0.4)]])
    return surface


def test_round_trip_with_trims_is_exact():
    surface = trimmed()
    text = exchange.dumps([surface])
    doc = json.loads(text)
    assert doc["version"] == 2
    assert len(doc["entities"][0]["trims"]) == 2 and len(doc["entities"][0]["trims"][0]) == 4
    (back,) = exchange.loads(text)
    assert exchange.dumps([back]) == text
    for loop, loop_back in zip(surface.trims, back.trims, strict=True):
        for a, b in zip(loop, loop_back, strict=True):
            assert np.array_equal(a.points, b.points) and np.array_equal(a.knots, b.knots)
            assert (a.weights is None) == (b.weights is None)
            if a.weights is not None:
                assert np.array_equal(a.weights, b.weights)


def test_orientation_outer_counter_clockwise_holes_clockwise():
    surface = trimmed()
    outer, hole = surface.trims
    assert trims.signed_area(outer) == pytest.approx(1.8 ** 2, rel=1e-12)
    # the circle's sampled polygon: the area is a little under pi r^2, and negative (a hole)
    assert -np.pi * 0.16 < trims.signed_area(hole) < -0.99 * np.pi * 0.16
    # reversal is exact: the same points, backwards
    c = hole[0]
    r = trims.reverse_curve(c)
    t = np.linspace(*c.domain, 7)
    assert np.allclose(r.evaluate(c.domain[0] + c.domain[1] - t), c.evaluate(t), atol=1e-15)


def test_untrimmed_surface_is_written_as_before():
    text = exchange.dumps([square_surface()])
    assert "trims" not in text
    (back,) = exchange.loads(text)
    assert not getattr(back, "trims", None)


def test_version_1_still_reads_but_not_with_trims():
    doc = json.loads(exchange.dumps([square_surface()]))
    doc["version"] = 1
    (back,) = exchange.loads(json.dumps(doc))
    assert back.shape == (4, 4)
    doc = json.loads(exchange.dumps([trimmed()]))
    doc["version"] = 1
    with pytest.raises(InputError, match=r"entity 0: plate: field 'trims' needs version 2"):
        exchange.loads(json.dumps(doc))


def edited(change):
    doc = json.loads(exchange.dumps([trimmed()]))
    change(doc["entities"][0]["trims"])
    return json.dumps(doc)


@pytest.mark.parametrize("change, message", [
    (lambda t: t[0].pop(),
     r"trimming loop 0 \(outer\) is not closed: a gap of [0-9.]+ on the surface"),
    (lambda t: t.__setitem__(1, [dict(c, points=[[u + 0.8, v] for u, v in c["points"]])
                                 for c in t[1]]), "loop 1 \\(hole\\) leaves the surface's domain"),
    (lambda t: t[1][0].__setitem__("weight", 1), r"field 'trims\[1\]\[0\].weight' is not a field"),
    (lambda t: t[0][0].__setitem__("points", [[0, 0, 0], [1, 0, 0]]),
     r"field 'trims\[0\]\[0\].points' must be a list of \[u, v\] points"),
    (lambda t: t[0][0]["knots"].pop(), r"trims\[0\]\[0\]: field 'knots' has 3 knots, expected 4"),
    (lambda t: t.append([]), r"field 'trims' must be a list of loops"),
])
def test_bad_trims_are_refused(change, message):
    with pytest.raises(InputError, match=message) as info:
        exchange.loads(edited(change))
    assert str(info.value).startswith("entity 0: plate")
