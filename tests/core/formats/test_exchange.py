"""The JSON exchange format: exact round trips for every kind, and a refusal for every bad file."""
import copy
import importlib.util
import json
import re

import numpy as np
import pytest
from hypothesis import given, strategies as st

from offset_inspector.core.formats import exchange
from offset_inspector.core.splines import basis
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError

HAS_TRIANGULAR = importlib.util.find_spec("offset_inspector.core.splines.triangular") is not None
needs_triangular = pytest.mark.skipif(not HAS_TRIANGULAR,
                                      reason="core/splines/triangular.py not there yet")


def strict_json(text):
    def refuse(literal):
        raise AssertionError(f"non-standard JSON literal {literal}")
    return json.loads(text, parse_constant=refuse)


def sample_surface():
    rng = np.random.default_rng(1)
    return BSplineSurface((3, 2), ([0, 0, 0, 0, 0.4, 1 / 3 + 0.5, 1, 1, 1, 1], [0, 0, 0, 1, 1, 1]),
                          rng.normal(size=(6, 3, 3)), rng.uniform(0.5, 2, (6, 3)), name="A",
                          meta={"method": "elber", "distance": 0.1, "certified_bound": 1e-17,
                                "source": ["S0", "S1"], "timings": {"fit": 0.25}, "ok": True})


def sample_entities():
    rng = np.random.default_rng(2)
    return [
        sample_surface(),
        BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 2, 2]), rng.normal(size=(2, 2, 3)),
                       name="flat"),
        BSplineCurve(3, [0, 0, 0, 0, 0.1, 0.7, 0.7, 1, 1, 1, 1], rng.normal(size=(7, 3)),
                     rng.uniform(0.1, 3, 7), name="c"),
        BSplineCurve(2, [0, 0, 0, 1, 1, 1], rng.normal(size=(3, 2)), name="planar"),
        exchange.ScalarSpline(2, [0, 0, 0, 0.5, 1, 1, 1], [0.1, 0.2, 0.15, 0.3], name="d(t)"),
        exchange.ScalarSpline((1, 2), ([0, 0, 1, 1], [0, 0, 0, 1, 1, 1]),
                              rng.uniform(size=(2, 3)), name="d(u,v)", meta={"unit": "mm"}),
    ]


def assert_same(a, b):
    assert type(a) is type(b) and a.name == b.name and a.meta == b.meta
    assert np.all(np.asarray(a.degree) == np.asarray(b.degree))
    knots_a = getattr(a, "knots", ())
    knots_b = getattr(b, "knots", ())
    knots_a, knots_b = (k if isinstance(k, tuple) else (k,) for k in (knots_a, knots_b))
    assert all(np.array_equal(x, y) for x, y in zip(knots_a, knots_b, strict=True))
    for field in ("points", "values", "weights", "indices"):
        x, y = getattr(a, field, None), getattr(b, field, None)
        assert (x is None) == (y is None), field
        if x is not None:
            assert np.array_equal(x, y), field  # bit for bit


def test_round_trip_every_kind_is_exact():
    entities = sample_entities()
    text = exchange.dumps(entities)
    back = exchange.loads(text)
    for a, b in zip(entities, back, strict=True):
        assert_same(a, b)
    assert exchange.dumps(back) == text
    doc = strict_json(text)
    assert doc["format"] == "offset-inspector" and doc["version"] == exchange.VERSION == 2
    assert [e["kind"] for e in doc["entities"]] == [
        "bspline_surface", "bspline_surface", "bspline_curve", "bspline_curve",
        "bspline_scalar", "bspline_scalar"]
    assert "weights" not in doc["entities"][1]  # polynomial: weights omitted


def test_file_round_trip(tmp_path):
    path = tmp_path / "e.json"
    exchange.write(path, sample_entities())
    first = path.read_text(encoding="utf-8")
    exchange.write(path, exchange.read(path))
    assert path.read_text(encoding="utf-8") == first


def test_points_index_along_u_then_v():
    doc = strict_json(exchange.dumps([sample_surface()]))
    assert len(doc["entities"][0]["points"]) == 6  # nu rows of nv points
    assert len(doc["entities"][0]["points"][0]) == 3


def test_empty_file_and_omitted_weights_and_meta():
    assert exchange.loads(exchange.dumps([])) == []
    (curve,) = exchange.loads(json.dumps({"format": "offset-inspector", "version": 1, "entities": [
        {"kind": "bspline_curve", "degree": 1, "knots": [0, 0, 1, 1],
         "points": [[0, 0, 0], [1, 2, 3]]}]}))
    assert curve.weights is None and curve.meta == {} and isinstance(curve.name, str)
    assert np.allclose(curve.evaluate([0.5]), [[0.5, 1, 1.5]], rtol=0, atol=1e-15)


def test_meta_numpy_values_written_as_numbers():
    s = sample_surface()
    s.meta = {"distance": np.float32(0.5), "counts": np.arange(3), "n": np.int64(7)}
    (back,) = exchange.loads(exchange.dumps([s]))
    assert back.meta == {"distance": 0.5, "counts": [0, 1, 2], "n": 7}


def test_unwritable_meta_is_refused_naming_entity_and_field():
    s = sample_surface()
    s.meta = {"bound": float("nan")}
    with pytest.raises(InputError, match=r"entity 0: A: field 'meta'.*NaN"):
        exchange.dumps([s])
    s.meta = {"what": object()}
    with pytest.raises(InputError, match=r"entity 0: A: field 'meta'"):
        exchange.dumps([s])


def test_scalar_spline_reproduces_linear_functions():
    # linear precision: values a + b * (Greville abscissae) give exactly a + b * t (de Boor)
    rng = np.random.default_rng(5)
    ku = np.r_[0, 0, 0, 0, np.sort(rng.uniform(size=3)), 1, 1, 1, 1]
    kv = np.r_[0, 0, 0, 0.3, 1, 1, 1]
    gu, gv = basis.greville(ku, 3), basis.greville(kv, 2)
    f = exchange.ScalarSpline((3, 2), (ku, kv), 0.5 + 2 * gu[:, None] - 3 * gv[None, :])
    u, v = rng.uniform(size=50), rng.uniform(size=50)
    assert np.allclose(f.evaluate(u, v), 0.5 + 2 * u - 3 * v, rtol=0, atol=1e-12)
    ders = f.derivatives(u, v, order=1)
    assert np.allclose(ders[1, 0], 2, rtol=0, atol=1e-12)
    assert np.allclose(ders[0, 1], -3, atol=1e-12)
    g = exchange.ScalarSpline(3, ku, 1 - gu)
    assert np.allclose(g.evaluate(u), 1 - u, rtol=0, atol=1e-12)


@given(st.integers(0, 2**32 - 1), st.booleans())
def test_scalar_spline_is_a_1_d_spline(seed, surface):
    """ScalarSpline holds its function as a spline of 1-D points (no coordinate carrying a
    value beside zeros): the spline's coefficients are the values, and the scalar's
    derivatives are the spline's only coordinate."""
    rng = np.random.default_rng(seed)
    ku, kv = np.r_[0, 0, 0, np.sort(rng.uniform(size=2)), 1, 1, 1], np.r_[0, 0, 0.4, 1, 1]
    values = rng.normal(size=(5, 3) if surface else (5,))
    f = exchange.ScalarSpline((2, 1) if surface else 2, (ku, kv) if surface else ku, values)
    assert f.spline.dim == 1 and np.array_equal(f.spline.points[..., 0], values)
    u, v = rng.uniform(size=(2, 30))
    if surface:
        assert np.array_equal(f.derivatives(u, v, 2), f.spline.derivatives(u, v, 2)[..., 0])
        assert np.array_equal(f.evaluate(u, v, grid=True), f.spline.evaluate(u, v, True)[..., 0])
    else:
        assert np.array_equal(f.derivatives(u, order=2), f.spline.derivatives(u, 2)[..., 0])


# ------------------------------------------------------------------- refusing bad files

def base_doc():
    return strict_json(exchange.dumps(sample_entities()))


def set_in(path, value):
    def mutate(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return mutate


def delete(path):
    def mutate(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        del target[path[-1]]
    return mutate


NAN, INF = float("nan"), float("inf")
E = "entities"
BAD = {  # rule: (mutation of the sample file, expected pieces of the message)
    "unknown kind": (set_in([E, 2, "kind"], "nurbs"), ["entity 2", "c", "'kind'", "nurbs"]),
    "missing kind": (delete([E, 1, "kind"]), ["entity 1", "'kind'"]),
    "kind not text": (set_in([E, 1, "kind"], ["bspline_surface"]), ["entity 1", "'kind'"]),
    "null knot vector": (set_in([E, 0, "knots", 0], None), ["entity 0: A", "knots[0]"]),
    "knots not a pair": (set_in([E, 0, "knots"], [0, 1]), ["entity 0: A", "knots[0]", "list"]),
    "one knot vector": (set_in([E, 0, "knots"], [[0, 1]]), ["entity 0: A", "'knots'", "2 knot"]),
    "missing points": (delete([E, 0, "points"]), ["entity 0: A", "'points' is missing"]),
    "missing knots": (delete([E, 2, "knots"]), ["entity 2: c", "'knots' is missing"]),
    "misspelt field": (set_in([E, 1, "weight"], [[1, 1], [1, 1]]), ["entity 1: flat", "'weight'"]),
    "knot count": (lambda d: d[E][0]["knots"][0].pop(), ["entity 0: A", "knots[0]", "expected 10"]),
    "curve knot count": (lambda d: d[E][2]["knots"].append(1.0), ["entity 2: c", "'knots'", "12"]),
    "weights count": (lambda d: d[E][2]["weights"].pop(), ["entity 2: c", "'weights'", "shape"]),
    "weights grid": (lambda d: d[E][0]["weights"].pop(), ["entity 0: A", "'weights'", "(6, 3)"]),
    "decreasing knots": (set_in([E, 0, "knots", 1, 4], 0.5),
                         ["entity 0: A", "knots[1]", "decreasing"]),
    "decreasing curve knots": (set_in([E, 2, "knots", 5], 0.05), ["entity 2: c", "decreasing"]),
    "zero weight": (set_in([E, 0, "weights", 2, 1], 0.0), ["entity 0: A", "'weights'", "positive"]),
    "negative weight": (set_in([E, 2, "weights", 0], -1.0),
                        ["entity 2: c", "'weights'", "positive"]),
    "NaN point": (set_in([E, 0, "points", 1, 1, 2], NAN), ["entity 0: A", "'points'", "NaN"]),
    "Infinity knot": (set_in([E, 2, "knots", 4], INF), ["entity 2: c", "'knots'", "NaN"]),
    "overflowing weight": (set_in([E, 0, "weights", 0, 0], "1e999"), ["entity 0: A", "'weights'"]),
    "NaN in meta": (set_in([E, 0, "meta", "timings", "fit"], NAN),
                    ["entity 0: A", "'meta'", "NaN"]),
    "NaN value": (set_in([E, 4, "values", 1], NAN), ["entity 4: d(t)", "'values'", "NaN"]),
    "degree 0": (set_in([E, 2, "degree"], 0), ["entity 2: c", "'degree'", "at least 1"]),
    "surface degree 0": (set_in([E, 0, "degree", 1], 0),
                         ["entity 0: A", "degree[1]", "at least 1"]),
    "degree boolean": (set_in([E, 3, "degree"], True), ["entity 3: planar", "'degree'", "integer"]),
    "degree float": (set_in([E, 3, "degree"], 2.0), ["entity 3: planar", "'degree'", "integer"]),
    "degree one number": (set_in([E, 0, "degree"], 3), ["entity 0: A", "'degree'", "2 integers"]),
    "degree above points": (set_in([E, 3, "degree"], 3),
                            ["entity 3: planar", "'points'", "at least"]),
    "2-D surface points": (lambda d: [r.__setitem__(j, p[:2]) for r in d[E][1]["points"]
                                      for j, p in enumerate(r)],
                           ["entity 1: flat", "'points'", "[x, y, z]"]),
    "flat surface points": (lambda d: d[E][1].__setitem__("points", d[E][1]["points"][0]),
                            ["entity 1: flat", "'points'", "nu x nv"]),
    "ragged points": (lambda d: d[E][0]["points"][2].pop(), ["entity 0: A", "'points'", "lengths"]),
    "4-D curve points": (lambda d: [p.append(0.0) for p in d[E][2]["points"]],
                         ["entity 2: c", "'points'", "4-D"]),
    "text point": (set_in([E, 3, "points", 0, 0], "0.5"), ["entity 3: planar", "'points'", "text"]),
    "null point": (set_in([E, 3, "points", 0, 0], None), ["entity 3: planar", "'points'"]),
    "name not text": (set_in([E, 1, "name"], 7), ["entity 1", "'name'", "string"]),
    "meta not object": (set_in([E, 1, "meta"], [1]), ["entity 1: flat", "'meta'", "object"]),
    "entity not object": (set_in([E, 1], [1, 2]), ["entity 1", "object"]),
    "values grid for a curve": (set_in([E, 4, "values"], [[1, 2], [3, 4]]),
                                ["entity 4", "'values'"]),
    "values count": (lambda d: d[E][5]["values"].pop(), ["entity 5: d(u,v)", "'values'"]),
    "scalar with points": (set_in([E, 4, "points"], [[0, 0, 0]]), ["entity 4: d(t)", "'points'"]),
    "scalar knot vectors": (lambda d: d[E][5]["knots"].pop(), ["entity 5: d(u,v)", "'knots'"]),
}
TOP_LEVEL_BAD = {
    "not JSON": ("{\"format\": ", ["not JSON", "line 1"]),
    "top level list": ("[]", ["top level"]),
    "wrong format": (json.dumps({"format": "obj", "version": 1, "entities": []}),
                     ["'format'", "obj"]),
    "missing format": (json.dumps({"version": 1, "entities": []}), ["'format'"]),
    "newer version": (json.dumps({"format": "offset-inspector", "version": 3, "entities": []}),
                      ["'version'", "3"]),
    "version true": (json.dumps({"format": "offset-inspector", "version": True, "entities": []}),
                     ["'version'"]),
    "entities not list": (json.dumps({"format": "offset-inspector", "version": 1, "entities": {}}),
                          ["'entities'"]),
    "unknown top field": (json.dumps({"format": "offset-inspector", "version": 1, "entities": [],
                                      "extra": 1}), ["'extra'"]),
}


def bad_text(mutate):
    doc = base_doc()
    mutate(doc)
    text = json.dumps(doc)  # writes NaN / Infinity literals, as a careless writer would
    return text.replace('"1e999"', "1e999")


@pytest.mark.parametrize("rule", sorted(BAD))
def test_bad_entity_is_refused_naming_entity_and_field(rule):
    mutate, pieces = BAD[rule]
    with pytest.raises(InputError) as info:
        exchange.loads(bad_text(mutate))
    message = str(info.value)
    assert all(p in message for p in pieces), message


@pytest.mark.parametrize("rule", sorted(TOP_LEVEL_BAD))
def test_bad_file_is_refused(rule):
    text, pieces = TOP_LEVEL_BAD[rule]
    with pytest.raises(InputError) as info:
        exchange.loads(text)
    assert all(p in str(info.value) for p in pieces), str(info.value)


def test_the_sample_file_itself_is_accepted():
    assert len(exchange.loads(bad_text(lambda d: None))) == len(sample_entities())


def test_read_names_the_path(tmp_path):
    with pytest.raises(InputError, match="missing.json: cannot read"):
        exchange.read(tmp_path / "missing.json")
    path = tmp_path / "bad.json"
    path.write_text(bad_text(BAD["zero weight"][0]), encoding="utf-8")
    with pytest.raises(InputError, match=r"bad\.json: entity 0: A: field 'weights'"):
        exchange.read(path)
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="bad.json: cannot read"):
        exchange.read(path)


def test_writing_an_unknown_object_is_refused():
    with pytest.raises(InputError, match="entity 1"):
        exchange.dumps([sample_surface(), {"kind": "bspline_surface"}])


# ------------------------------------------------------------------- triangular patches

def sample_triangle():
    from offset_inspector.core.splines.triangular import TriangularBezier
    degree = 2
    indices = [[2, 0, 0], [1, 1, 0], [0, 2, 0], [1, 0, 1], [0, 1, 1], [0, 0, 2]]
    rng = np.random.default_rng(3)
    trim = {"inequalities": [{"indices": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                              "coeffs": [1.0, -0.5, 0.25]}]}
    return TriangularBezier(degree, indices, rng.normal(size=(6, 3)), rng.uniform(0.5, 2, 6), trim,
                            "t", {"method": "exact"})


@needs_triangular
def test_triangular_round_trip_is_exact():
    tri = sample_triangle()
    text = exchange.dumps([tri])
    (back,) = exchange.loads(text)
    assert_same(tri, back)
    assert exchange.dumps([back]) == text
    assert [np.array_equal(p.coeffs, q.coeffs) for p, q in zip(tri.trim, back.trim)] == [True]
    doc = strict_json(text)["entities"][0]
    assert doc["kind"] == "triangular_bezier"
    assert doc["trim"]["inequalities"][0]["coeffs"] == [1.0, -0.5, 0.25]


@needs_triangular
def test_triangular_points_follow_their_indices_in_any_order():
    tri = sample_triangle()
    doc = strict_json(exchange.dumps([tri]))
    entity = doc["entities"][0]
    order = [5, 2, 0, 4, 1, 3]
    for field in ("indices", "points", "weights"):
        entity[field] = [entity[field][i] for i in order]
    (back,) = exchange.loads(json.dumps(doc))
    u, v = np.random.default_rng(4).dirichlet([1, 1, 1], 20)[:, :2].T
    assert np.allclose(back.evaluate(u, v), tri.evaluate(u, v), rtol=0, atol=1e-14)
    assert np.array_equal(back.control_point(0, 2, 0), tri.control_point(0, 2, 0))


TRI_BAD = {
    "index sum": (set_in([E, 0, "indices", 1], [1, 1, 1]), ["'indices'", "sum to the degree 2"]),
    "repeated index": (set_in([E, 0, "indices", 1], [2, 0, 0]), ["'indices'", "exactly once"]),
    "missing index": (lambda d: d[E][0]["indices"].pop(), ["'indices'", "exactly once"]),
    "points count": (lambda d: d[E][0]["points"].pop(), ["'points'", "6 points"]),
    "2-D points": (lambda d: [p.pop() for p in d[E][0]["points"]], ["'points'", "[x, y, z]"]),
    "index not integer": (set_in([E, 0, "indices", 0], [2.5, 0, -0.5]), ["'indices'", "triples"]),
    "weight zero": (set_in([E, 0, "weights", 4], 0.0), ["'weights'", "positive"]),
    "NaN point": (set_in([E, 0, "points", 2, 0], NAN), ["'points'", "NaN"]),
    "trim coeffs": (lambda d: d[E][0]["trim"]["inequalities"][0]["coeffs"].pop(),
                    ["trim.inequalities[0].coeffs"]),
    "trim indices": (set_in([E, 0, "trim", "inequalities", 0, "indices", 0], [2, 0, 0]),
                     ["trim.inequalities[0].indices"]),
    "trim shape": (set_in([E, 0, "trim"], [1]), ["'trim'"]),
    "degree 0": (set_in([E, 0, "degree"], 0), ["'degree'"]),
}


@needs_triangular
@pytest.mark.parametrize("rule", sorted(TRI_BAD))
def test_bad_triangular_is_refused(rule):
    mutate, pieces = TRI_BAD[rule]
    doc = strict_json(exchange.dumps([sample_triangle()]))
    mutate(doc)
    with pytest.raises(InputError) as info:
        exchange.loads(json.dumps(doc))
    assert all(p in str(info.value) for p in ["entity 0: t"] + pieces), str(info.value)


# ------------------------------------------------------------------- random splines

floats = st.floats(allow_nan=False, allow_infinity=False, width=64, min_value=-1e300,
                   max_value=1e300)


@st.composite
def knot_vectors(draw, degree, count):
    # (on a grid of 1e-4: knots closer than 1e-12 of their size are refused as one knot)
    inner = [i / 1e4 for i in draw(st.lists(st.integers(1, 10**4 - 1),
                                            min_size=count - degree - 1,
                                            max_size=count - degree - 1))]
    lo = draw(st.floats(-1e3, 1e3))
    span = draw(st.floats(1e-3, 1e3))
    inner = sorted(lo + span * np.asarray(inner))
    return np.r_[[lo] * (degree + 1), inner, [lo + span] * (degree + 1)]


@st.composite
def splines(draw):
    surface = draw(st.booleans())
    dims = 2 if surface else 1
    degree = [draw(st.integers(1, 4)) for _ in range(dims)]
    count = [d + 1 + draw(st.integers(0, 3)) for d in degree]
    knots = [draw(knot_vectors(d, n)) for d, n in zip(degree, count)]
    shape = tuple(count) + (3,)
    points = np.array(draw(st.lists(floats, min_size=int(np.prod(shape)),
                                    max_size=int(np.prod(shape))))).reshape(shape)
    weights = None
    if draw(st.booleans()):
        weights = np.array(draw(st.lists(st.floats(1e-6, 1e6), min_size=int(np.prod(count)),
                                         max_size=int(np.prod(count))))).reshape(count)
    meta = {"distance": draw(floats), "source": [draw(st.text(max_size=5))]}
    name = draw(st.text(max_size=8))
    if surface:
        return BSplineSurface(degree, knots, points, weights, name, meta)
    return BSplineCurve(degree[0], knots[0], points, weights, name, meta)


@given(st.lists(splines(), min_size=1, max_size=3))
def test_random_splines_round_trip_bit_for_bit(entities):
    text = exchange.dumps(entities)
    back = exchange.loads(text)
    for a, b in zip(entities, back, strict=True):
        assert_same(a, b)
    assert exchange.dumps(back) == text
    strict_json(text)


def test_copy_of_sample_is_unchanged_by_reading():
    doc = base_doc()
    before = copy.deepcopy(doc)
    exchange.loads(json.dumps(doc))
    assert doc == before


def test_byte_order_mark_is_tolerated(tmp_path):
    path = tmp_path / "bom.json"
    path.write_bytes(b"\xef\xbb\xbf" + exchange.dumps(sample_entities()).encode())
    assert len(exchange.read(path)) == len(sample_entities())


def json_paths(value, prefix=()):
    """Every path into a JSON value (dict keys and list indices)."""
    yield prefix
    children = value.items() if isinstance(value, dict) else \
        enumerate(value) if isinstance(value, list) else ()
    for key, child in children:
        yield from json_paths(child, prefix + (key,))


BASE_PATHS = list(json_paths(base_doc()))[1:]
json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 10**20) | st.floats() | st.text(max_size=4),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=3), inner,
                                                                  max_size=2), max_leaves=6)


@given(st.sampled_from(BASE_PATHS), json_values)
def test_any_corruption_gives_input_error_or_a_valid_result(path, value):
    text = bad_text(set_in(list(path), value))
    try:
        entities = exchange.loads(text)
    except InputError as err:
        assert str(err).startswith(("entity ", "field ")), err
    else:
        assert exchange.loads(exchange.dumps(entities)) is not None


@needs_triangular
@given(st.data())
def test_any_corruption_of_a_triangle_gives_input_error_or_a_valid_result(data):
    doc = strict_json(exchange.dumps([sample_triangle()]))
    path = data.draw(st.sampled_from(list(json_paths(doc))[1:]))
    set_in(list(path), data.draw(json_values))(doc)
    try:
        exchange.loads(json.dumps(doc))
    except InputError as err:
        assert str(err).startswith(("entity ", "field ")), err


# ------------------------------------------------------------------ hostile files (issue 18)

def sample_text_with(path, literal):
    """The sample file with the value at `path` replaced by the raw JSON text `literal`."""
    return bad_text(set_in(list(path), "@@")).replace('"@@"', literal)


@pytest.mark.parametrize("path, depth", [([E, 0, "points"], 990), ([E, 0, "points"], 5000),
                                         ([E, 0, "points"], 100000), ([E, 1, "meta"], 995),
                                         ([E, 1, "meta"], 3000)])
def test_nesting_deeper_than_the_recursion_limit_is_refused(path, depth):
    text = sample_text_with(path, "[" * depth + "1" + "]" * depth)
    with pytest.raises(InputError, match=f"nested {depth + 3} levels deep, at most 64"):
        exchange.loads(text)


def test_nesting_depth_ignores_brackets_in_strings():
    assert exchange.nesting_depth('{"a": "[[[[\\"[[", "b": [[1]]}') == 3
    assert exchange.nesting_depth("") == 0


@pytest.mark.parametrize("path, field", [([E, 0, "points", 0, 0, 1], "'points'"),
                                         ([E, 2, "weights", 3], "'weights'"),
                                         ([E, 0, "knots", 1, 0], "'knots[1]'"),
                                         ([E, 4, "values", 0], "'values'")])
def test_a_5000_digit_number_is_refused_naming_the_field(path, field):
    with pytest.raises(InputError, match="beyond the range of a double") as info:
        exchange.loads(sample_text_with(path, "9" * 5000))
    assert f"field {field}" in str(info.value)


@pytest.mark.parametrize("path, field", [([E, 0, "degree", 0], "'degree[0]'"),
                                         ([E, 2, "degree"], "'degree'")])
def test_a_5000_digit_degree_is_refused(path, field):
    with pytest.raises(InputError, match=re.escape(f"field {field} must be an integer, got a "
                                                   "number beyond")):
        exchange.loads(sample_text_with(path, "3" * 5000))


def test_long_integers_within_range_still_read():
    entities = exchange.loads(sample_text_with([E, 0, "points", 0, 0, 1], "1" + "0" * 30))
    assert entities[0].points[0, 0, 1] == 1e30


@pytest.mark.parametrize("literal", ["true", "false"])
@pytest.mark.parametrize("path, pieces", [
    ([E, 0, "points", 1, 2, 0], ["entity 0: A", "'points' holds {} at [1, 2, 0]"]),
    ([E, 3, "points", 2, 1], ["entity 3: planar", "'points' holds {} at [2, 1]"]),
    ([E, 0, "weights", 5, 2], ["entity 0: A", "'weights' holds {} at [5, 2]"]),
    ([E, 2, "knots", 0], ["entity 2: c", "'knots' holds {} at [0]"]),
    ([E, 0, "knots", 0, 9], ["entity 0: A", "'knots[0]' holds {} at [9]"]),
    ([E, 5, "values", 1, 1], ["entity 5: d(u,v)", "'values' holds {} at [1, 1]"]),
    ([E, 0, "degree", 1], ["entity 0: A", "'degree[1]' must be an integer, got {}"]),
    ([E, 2, "degree"], ["entity 2: c", "'degree' must be an integer, got {}"]),
])
def test_a_json_boolean_is_not_a_number(path, pieces, literal):
    with pytest.raises(InputError) as info:
        exchange.loads(sample_text_with(path, literal))
    assert all(p.format(literal) in str(info.value) for p in pieces), str(info.value)


@given(st.integers(-1021, 1022), st.integers(0, 2**32))
def test_weights_of_one_extreme_scale_are_scaled_and_the_spline_is_unchanged(exponent, seed):
    """A rational spline is unchanged when all its weights are scaled by one factor: the reader
    brings weights of any one scale to about 1, exactly (a power of two)."""
    rng = np.random.default_rng(seed)
    surface = BSplineSurface((2, 2), ([0, 0, 0, 0.5, 1, 1, 1], [0, 0, 0, 1, 1, 1]),
                             rng.normal(size=(4, 3, 3)), rng.uniform(0.5, 2, (4, 3)))
    doc = strict_json(exchange.dumps([surface]))
    scaled = np.ldexp(surface.weights, exponent)
    if not np.all(scaled > 0) or not np.all(np.isfinite(scaled)):
        return  # (the scale leaves the doubles)
    doc[E][0]["weights"] = scaled.tolist()
    read = exchange.loads(json.dumps(doc))[0]
    assert 2.0 ** -64 <= read.weights.min() and read.weights.max() <= 2.0 ** 64
    ratio = read.weights / surface.weights
    assert np.all(ratio == ratio.flat[0]) and np.log2(ratio.flat[0]).is_integer()
    u, v = rng.uniform(size=20), rng.uniform(size=20)
    assert np.allclose(read.evaluate(u, v), surface.evaluate(u, v), rtol=0, atol=1e-9)
    if -60 <= exponent <= 60:  # ordinary weights are read as written
        assert np.array_equal(read.weights, scaled)


def test_subnormal_weights_of_one_value_read_as_ones():
    doc = base_doc()
    doc[E][2]["weights"] = [5e-324] * len(doc[E][2]["weights"])
    assert np.array_equal(exchange.loads(json.dumps(doc))[2].weights, np.ones(7))


@pytest.mark.parametrize("low, high, ratio", [(1e-300, 1e300, "beyond 1e308"),
                                              (1e-30, 1e30, "1e+60"),
                                              (5e-324, 1.0, "beyond 1e308")])
def test_weights_of_mixed_extreme_scale_are_refused(low, high, ratio):
    doc = base_doc()
    doc[E][2]["weights"][1], doc[E][2]["weights"][4] = low, high
    with pytest.raises(InputError, match=f"entity 2: c: field 'weights' spans .* a ratio of "
                                         f"{re.escape(ratio)}: at most 1e\\+50"):
        exchange.loads(json.dumps(doc))


def test_writing_non_finite_values_is_a_non_finite_result_and_writes_nothing(tmp_path):
    surface = sample_surface()
    surface.meta["certified_bound"] = float("nan")
    path = tmp_path / "out.json"
    path.write_text("older")
    with pytest.raises(exchange.NonFiniteResult, match="entity 0: A: field 'meta' holds NaN"):
        exchange.write(path, [surface])
    assert path.read_text() == "older" and sorted(tmp_path.iterdir()) == [path]


def test_a_failed_write_leaves_no_partial_file_and_names_the_file(tmp_path):
    target = tmp_path / "taken"
    target.mkdir()  # the rename into place fails: a folder is there
    with pytest.raises(InputError, match="taken: cannot write"):
        exchange.write_atomic(target, "text")
    assert [p.name for p in tmp_path.iterdir()] == ["taken"] and not list(target.iterdir())
    with pytest.raises(InputError, match="missing/out.json: cannot write: No such file"):
        exchange.write_atomic(tmp_path / "missing" / "out.json", b"bytes")
    with pytest.raises(InputError, match="an empty output file name"):
        exchange.write_atomic("", "text")
    exchange.write_atomic(tmp_path / "ok.txt", "é")
    assert (tmp_path / "ok.txt").read_bytes() == "é".encode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.txt", "taken"]


@pytest.mark.parametrize("scale, pieces", [
    (1e-300, ["entity 2: c", "'knots' spans [0, 1e-300]", "within [1e-30, 1e+30]"]),
    (1e300, ["entity 2: c", "'knots' spans [0, 1e+300]", "rescale the knots"]),
])
def test_knots_of_a_range_too_short_or_long_to_compute_with_are_refused(scale, pieces):
    doc = base_doc()
    doc[E][2]["knots"] = [k * scale for k in doc[E][2]["knots"]]
    with pytest.raises(InputError) as info:
        exchange.loads(json.dumps(doc))
    assert all(p in str(info.value) for p in pieces), str(info.value)


@pytest.mark.parametrize("gap, refused", [(1e-15, True), (5e-13, True), (2e-12, False)])
def test_knots_closer_than_1e_12_of_their_size_are_refused(gap, refused):
    doc = base_doc()
    doc[E][0]["knots"][0][5] = doc[E][0]["knots"][0][4] + gap  # 0.4 and 0.4 + gap
    if refused:
        with pytest.raises(InputError, match=r"entity 0: A: field 'knots\[0\]' has knots 0.4 "
                                             r"and 0.4\d* only .* apart, below 1e-12"):
            exchange.loads(json.dumps(doc))
    else:
        assert exchange.loads(json.dumps(doc))[0].knots[0][5] == 0.4 + gap


@given(st.floats(-30, 30), st.floats(-1e6, 1e6))
def test_knots_rescaled_within_range_read_as_the_same_shape(exponent, shift):
    """An affine change of the knots leaves the spline's shape unchanged; any within the range
    and resolution reads."""
    surface = sample_surface()
    factor = 10.0 ** exponent
    size = max(factor, abs(shift), abs(shift + factor))
    if factor * 0.0667 < 1e-12 * size:  # (the shortest span of the sample: 0.4 .. 0.8333 ...)
        return
    doc = strict_json(exchange.dumps([surface]))
    doc[E][0]["knots"][1] = [shift + factor * k for k in doc[E][0]["knots"][1]]
    read = exchange.loads(json.dumps(doc))[0]
    u = np.linspace(0, 1, 5)
    v = np.linspace(*read.domain[1], 5)
    rounding = np.spacing(size) / factor  # the knots' own rounding, in the old parameter
    assert np.allclose(read.evaluate(u, v, grid=True),
                       surface.evaluate(u, np.linspace(0, 1, 5), grid=True), rtol=0,
                       atol=1e-9 + 1e3 * rounding)
