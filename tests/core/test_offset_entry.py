"""core/offset.py: the common checks every method gets, and the dispatch."""
import numpy as np
import pytest

from offset_inspector.core import offset, primitives
from offset_inspector.core.errors import InputError

SPHERE = primitives.sphere(2.0)


@pytest.mark.parametrize("kwargs, message", [
    (dict(method="elber", distance=0.0), "must not be 0"),
    (dict(method="elber", distance=float("nan")), "finite length"),
    (dict(method="elber", distance=1.0, tolerance=0.0), "positive length"),
    (dict(method="elber", distance=1.0, tolerance=-1e-3), "positive length"),
    (dict(method="spline-magic", distance=1.0), "unknown offset method 'spline-magic'"),
])
def test_bad_arguments_are_refused(kwargs, message):
    with pytest.raises(InputError, match=message):
        offset.offset([SPHERE], **kwargs)


def test_nothing_to_offset_is_refused():
    with pytest.raises(InputError, match="nothing to offset"):
        offset.offset([], "elber", 1.0)


def test_a_method_without_its_module_says_not_available(monkeypatch):
    monkeypatch.setitem(offset.METHODS, "elber", "no_such_method_module")
    with pytest.raises(InputError, match="offset method 'elber': not available yet"):
        offset.offset([SPHERE], "elber", 1.0, 1e-3)


def test_summary_lines_name_the_result_and_its_figures():
    sphere = primitives.sphere(1.0)
    sphere.meta.update(certified_bound=1e-5, seconds=0.1)
    assert offset.summary_lines([sphere]) == ["sphere certified_bound=1e-05"]
    # the error both ways and the exact method's spline distance, by their names
    sphere.meta.update(max_error=0.3, max_error_to_offset=0.3, max_error_from_offset=0.2,
                       spline_distance=0.25, error_measure="sampled")
    assert offset.summary_lines([sphere]) == [
        "sphere certified_bound=1e-05 max_error=0.3 max_error_to_offset=0.3 "
        "max_error_from_offset=0.2 spline_distance=0.25"]


@pytest.mark.parametrize("method", ["elber", "pair", "farouki", "hoschek", "independent",
                                    "exact"])
def test_a_surface_collapsed_to_a_point_is_refused_by_every_method(method):
    from offset_inspector.core.bspline import BSplineSurface
    point = BSplineSurface((3, 3), ([0] * 4 + [1] * 4, [0] * 4 + [1] * 4),
                           np.ones((4, 4, 3)), name="point")
    with pytest.raises(InputError, match="point: the surface normal is undefined"):
        offset.offset([point, SPHERE], method, 0.5, 0.1)
