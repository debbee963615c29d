"""core/offset.py: the common checks every method gets, and the dispatch."""
import numpy as np
import pytest

from offset_inspector.core import offset
from offset_inspector.core.models import primitives
from offset_inspector.core.errors import InputError

from ..conftest import ROOT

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


def test_one_table_of_methods_feeds_the_command_line_the_operator_and_the_batch():
    """core.methods.METHODS is the only list of methods: --method's choices, --methods' check,
    the operator's enum (read from the source: no bpy here), the batch's default set."""
    from offset_inspector.batch import cli, inspect
    from offset_inspector.core import methods
    assert methods.NAMES == ("elber", "pair", "exact", "farouki", "hoschek", "independent")
    offset_parser = cli.build_parser()._subparsers._group_actions[0].choices["offset"]
    (method_action,) = [a for a in offset_parser._actions if a.dest == "method"]
    assert tuple(method_action.choices) == methods.NAMES
    assert cli.method_list("exact, elber") == ("exact", "elber")
    with pytest.raises(ValueError):
        cli.method_list("elber,magic")
    assert inspect.METHODS == methods.BATCH_DEFAULT == ("elber", "pair", "independent")
    assert [item[0] for item in methods.ENUM_ITEMS] == [n.upper() for n in methods.NAMES]
    source = (ROOT / "operators" / "offset.py").read_text()
    assert "ENUM_ITEMS" in source and "'INDEPENDENT'" not in source  # no second list there
    for method in methods.METHODS:
        assert callable(method.offset_entities) and method.paper


def test_the_chosen_method_is_called_with_the_common_arguments(monkeypatch):
    from dataclasses import replace
    from offset_inspector.core import methods
    calls = []

    def record(entities, distance, tolerance, **options):
        calls.append((len(entities), distance, tolerance, options))
        return []
    monkeypatch.setitem(methods._BY_NAME, "elber", replace(methods.method("elber"),
                                                           offset_entities=record))
    offset.offset([SPHERE], "elber", 1, 1e-3, fit="polygon", grid=None)
    assert calls == [(1, 1.0, 1e-3, {"fit": "polygon"})]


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
    from offset_inspector.core.splines.bspline import BSplineSurface
    point = BSplineSurface((3, 3), ([0] * 4 + [1] * 4, [0] * 4 + [1] * 4),
                           np.ones((4, 4, 3)), name="point")
    with pytest.raises(InputError, match="point: the surface normal is undefined"):
        offset.offset([point, SPHERE], method, 0.5, 0.1)
