"""Hostile input to the batch command (issue 18): every case ends in exit 0 with a correct,
readable result, or exit 2 with exactly one line on stderr naming what is wrong; never a
traceback, never a half-written or partial output file, never a numpy warning printed.

Most cases call cli.main in this process (the same code `python <repo>` runs, stdout / stderr
captured); the few that need a process of their own (a file-size limit, stdout on /dev/full,
the real entry point) run `python <repo> ...` in a subprocess.
"""
import contextlib
import io
import json
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.batch import cli, inputs
from offset_inspector.core import offset
from offset_inspector.core.formats import exchange
from offset_inspector.core.splines.bspline import (BSplineCurve, BSplineSurface,
                                                   bounding_box_diagonal)
from offset_inspector.core.errors import InputError

from ..support import REPO, assert_refused, run_command, run_limited

PREFIX = "offset_inspector: "


@pytest.fixture(autouse=True)
def no_progress_lines(monkeypatch):
    """No progress lines (batch/progress.py) in these runs, in this process or a subprocess,
    however slow a loaded machine makes them: a fault after the work (a file-size limit, a
    full disk) must be the one line on stderr (tests/core/test_progress.py tests them)."""
    monkeypatch.setenv("OFFSET_INSPECTOR_PROGRESS_AFTER", "off")


def sheet(name="sheet", weights=(1.0, 0.8, 1.0)):
    """A small rational quadratic x linear sheet: every method that takes one surface offsets
    it in about 0.1 s."""
    points = np.array([[[0, 0, 0], [0, 1, 0]], [[0.5, 0, 0.2], [0.5, 1, 0.2]],
                       [[1, 0, 0], [1, 1, 0]]], dtype=float)
    w = None if weights is None else np.repeat(np.asarray(weights, float)[:, None], 2, axis=1)
    return BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), points, w, name=name)


def arc():
    return BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [0.5, 0.3], [1, 0]], [1, 0.8, 1],
                        name="arc")


BASE_DOC = json.loads(exchange.dumps([sheet(), arc()]))


def run_main(*argv):
    """(exit code, stdout, stderr) of cli.main(argv) in this process."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exit_:  # (main returns its code; a SystemExit is a bug)
            code = ("SystemExit", exit_.code)
    return code, out.getvalue(), err.getvalue()


def assert_one_line_refusal(code, err, *pieces):
    lines = err.splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1 and lines[0].startswith(PREFIX), err
    assert "Traceback" not in err and "Warning" not in err, err
    assert all(p in lines[0] for p in pieces), lines[0]
    return lines[0]


def leftovers(folder):
    """Temporary files of core.formats.exchange.atomic_path left in a folder (there must be
    none)."""
    return [p.name for p in pathlib.Path(folder).iterdir() if ".tmp" in p.name]


def check_outcome(code, err, output, folder):
    """The rule of issue 18 for one offset run: 0 and a readable result, or 2 and one line and
    no output; never a temporary file left behind."""
    assert not leftovers(folder), leftovers(folder)
    if code == 0:
        assert err == "", err
        results = exchange.read(output)
        assert results, "an empty result"
        for entity in results:
            assert np.all(np.isfinite(entity.points))
    else:
        assert_one_line_refusal(code, err)
        assert not pathlib.Path(output).exists()


def offset_text(text, folder, method="elber", distance="0.1"):
    source, output = pathlib.Path(folder) / "in.json", pathlib.Path(folder) / "out.json"
    source.write_text(text, encoding="utf-8")
    code, _, err = run_main("offset", source, "--method", method, "--distance", distance,
                            "-o", output)
    check_outcome(code, err, output, folder)
    return code, err.strip()


def doc_with(mutate, doc=None):
    doc = json.loads(json.dumps(BASE_DOC if doc is None else doc))
    mutate(doc)
    return doc


def nested(depth, leaf="0"):
    return "[" * depth + leaf + "]" * depth


# ------------------------------------------------------------------ the issue's cases

def entity0(change):
    def mutate(doc):
        change(doc["entities"][0])
    return json.dumps(doc_with(mutate))


def weights_times(factor):
    def change(e):
        e["weights"] = (np.array(e["weights"]) * factor).tolist()
    return entity0(change)


def mixed_weights(e):
    e["weights"] = [[1e-300, 1.0], [1.0, 1.0], [1.0, 1e300]]


ISSUE_CASES = {  # name: (text of the input file, exit code, pieces of the one line)
    "points nested 990": (entity0(lambda e: e.__setitem__("points", "@")).replace(
        '"@"', nested(990)), 2, ["nested 993 levels deep", "at most 64"]),
    "points nested 5000": (entity0(lambda e: e.__setitem__("points", "@")).replace(
        '"@"', nested(5000)), 2, ["nested 5003 levels deep"]),
    "points nested 100000": (entity0(lambda e: e.__setitem__("points", "@")).replace(
        '"@"', nested(100000)), 2, ["nested 100003 levels deep"]),
    "meta nested 995": (entity0(lambda e: e.__setitem__("meta", {"a": "@"})).replace(
        '"@"', nested(995)), 2, ["nested 999 levels deep"]),
    "meta nested 3000": (entity0(lambda e: e.__setitem__("meta", {"a": "@"})).replace(
        '"@"', nested(3000)), 2, ["nested 3004 levels deep"]),
    "5000-digit coordinate": (entity0(lambda e: e["points"][0][0].__setitem__(0, "@")).replace(
        '"@"', "7" * 5000), 2, ["entity 0: sheet", "'points'", "beyond the range of a double"]),
    "5000-digit degree": (entity0(lambda e: e["degree"].__setitem__(0, "@")).replace(
        '"@"', "2" * 5000), 2, ["entity 0: sheet", "'degree[0]'", "must be an integer"]),
    "true coordinate": (entity0(lambda e: e["points"][1][0].__setitem__(2, True)), 2,
                        ["entity 0: sheet", "'points' holds true at [1, 0, 2]"]),
    "true weight": (entity0(lambda e: e["weights"][0].__setitem__(1, True)), 2,
                    ["entity 0: sheet", "'weights' holds true at [0, 1]"]),
    "true knot": (entity0(lambda e: e["knots"][0].__setitem__(0, True)), 2,
                  ["entity 0: sheet", "'knots[0]' holds true at [0]"]),
    "false knot": (entity0(lambda e: e["knots"][1].__setitem__(0, False)), 2,
                   ["entity 0: sheet", "'knots[1]' holds false at [0]"]),
    "true degree": (entity0(lambda e: e["degree"].__setitem__(1, True)), 2,
                    ["entity 0: sheet", "'degree[1]' must be an integer, got true"]),
    "weights 1e-300": (weights_times(1e-300), 0, []),
    "weights 1e300": (weights_times(1e300), 0, []),
    "weights subnormal": (weights_times(5e-324 / 0.8), 0, []),
    "weights of mixed extreme scale": (entity0(mixed_weights), 2,
                                       ["entity 0: sheet", "'weights'", "ratio of beyond 1e308"]),
    "coordinates x 1e-200": (json.dumps(doc_with(lambda d: [e.__setitem__(
        "points", (np.array(e["points"]) * 1e-200).tolist()) for e in d["entities"]])), 2,
        ["model is too small", "1.428e-200", "at least 1e-30", "scale it up"]),
    "knots x 1e-300": (entity0(lambda e: e.__setitem__(
        "knots", [(np.array(k) * 1e-300).tolist() for k in e["knots"]])), 2,
        ["entity 0: sheet", "'knots[0]' spans [0, 1e-300]", "within [1e-30, 1e+30]"]),
    "knots 1e-15 apart": (entity0(lambda e: e.__setitem__("knots", [
        [0, 0, 0, 0.5, 0.5 + 1e-15, 1, 1, 1], [0, 0, 1, 1]]) or e.__setitem__(
        "points", e["points"] + e["points"][:2]) or e.__setitem__(
        "weights", e["weights"] + e["weights"][:2])), 2,
        ["entity 0: sheet", "'knots[0]' has knots 0.5 and 0.500000000000001", "below 1e-12"]),
}


@pytest.mark.parametrize("case", sorted(ISSUE_CASES))
def test_issue_18_case(case, tmp_path):
    text, expected, pieces = ISSUE_CASES[case]
    code, line = offset_text(text, tmp_path)
    assert code == expected, line
    assert all(p in line for p in pieces), line


def test_uniform_extreme_weights_give_the_unscaled_offset(tmp_path):
    """Scaling every weight by one factor leaves the spline, hence its offset, unchanged."""
    plain, _ = offset_text(weights_times(1.0), tmp_path)
    reference = exchange.read(tmp_path / "out.json")
    for factor in (1e-300, 1e300):
        assert offset_text(weights_times(factor), tmp_path)[0] == plain == 0
        for got, want in zip(exchange.read(tmp_path / "out.json"), reference, strict=True):
            u = np.linspace(*got.domain[0], 7) if got.kind == "bspline_surface" else None
            if u is None:
                continue
            v = np.linspace(*got.domain[1], 7)
            assert np.allclose(got.evaluate(u, v, grid=True), want.evaluate(u, v, grid=True),
                               rtol=0, atol=1e-12)


def test_a_distance_field_zero_everywhere_is_refused(tmp_path):
    source, field, output = tmp_path / "in.json", tmp_path / "d.json", tmp_path / "out.json"
    exchange.write(source, [sheet()])
    exchange.write(field, [exchange.ScalarSpline((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]),
                                                 np.zeros((2, 2)), name="d")])
    code, _, err = run_main("offset", source, "--method", "elber", "--distance-field", field,
                            "-o", output)
    assert_one_line_refusal(code, err, "d.json", "0 everywhere")
    assert not output.exists()


def test_a_tiny_model_refuses_every_distance_a_large_one_refuses_too_far(tmp_path):
    tiny = sheet()
    tiny.points *= 1e-200
    with pytest.raises(InputError, match="too small"):
        inputs.check_distance_scale([tiny], 1e-201)
    with pytest.raises(InputError, match="absurd"):
        inputs.check_distance_scale([sheet()], 1e7)
    with pytest.raises(InputError, match="too small to compute"):
        inputs.check_distance_scale([sheet()], 1e-40)
    assert inputs.check_distance_scale([sheet()], 1e6) == 1e6  # at the limit (diagonal 1.43)
    assert bounding_box_diagonal(tiny) == pytest.approx(np.sqrt(2.04) * 1e-200, rel=1e-12)


@pytest.mark.parametrize("distance", ["1e9", "1e30", "-4e7", "1e-40"])
@pytest.mark.parametrize("command", ["offset", "diagnose"])
def test_the_batch_refuses_a_distance_in_the_words_of_the_one_rule(tmp_path, command, distance):
    """The batch's refusal is core.offset.check_distance_scale's message, word for word: the
    operators (tests/blender/test_hostile_operators.py) say the same for the same model."""
    source = tmp_path / "in.json"
    exchange.write(source, [sheet()])
    with pytest.raises(InputError) as rule:
        offset.check_distance_scale([sheet()], float(distance))
    tail = ["--method", "elber", "-o", tmp_path / "out.json"] if command == "offset" else [
        "--out", tmp_path / "d"]
    code, _, err = run_main(command, source, "--distance", distance, *tail)
    assert assert_one_line_refusal(code, err) == PREFIX + str(rule.value)
    assert not (tmp_path / "out.json").exists() and not (tmp_path / "d").exists()


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(1e-3, 1e3))
def test_the_length_rule_refuses_exactly_the_absurd_and_the_non_finite(distance, scale):
    """check_distance_scale passes a distance iff it is finite, at most 1e6 diagonals of the
    model and at most 1e30, and 0 or at least 1e-30; what passes comes back as it was."""
    model = sheet()
    model.points *= scale
    diagonal = bounding_box_diagonal(model)
    size = abs(distance)
    fine = (np.isfinite(distance) and size <= offset.DISTANCE_TO_MODEL * diagonal
            and size <= offset.LARGEST_LENGTH and (size == 0 or size >= offset.SMALLEST_LENGTH))
    if fine:
        assert offset.check_distance_scale([model], distance) == distance
    else:
        with pytest.raises(InputError, match="finite|absurd|too small|too large"):
            offset.check_distance_scale([model], distance)


@pytest.mark.parametrize("tolerance", [-1.0, 0.0, float("nan"), float("inf")])
def test_a_tolerance_not_positive_and_finite_is_refused_by_the_one_rule(tolerance):
    with pytest.raises(InputError, match="tolerance must be a positive length"):
        offset.check_tolerance(tolerance)
    with pytest.raises(InputError, match="tolerance must be a positive length"):
        offset.offset([sheet()], "elber", 0.1, tolerance)
    assert offset.check_tolerance(None) is None and offset.check_tolerance(1e-3) == 1e-3


@pytest.mark.parametrize("thickness, words", [(0.0, "shell thickness is 0"),
                                              (float("nan"), "finite"), (float("inf"), "finite"),
                                              (1e9, "absurd")])
def test_a_shell_thickness_of_zero_or_not_finite_or_absurd_is_refused(thickness, words):
    with pytest.raises(InputError, match=words):
        offset.check_thickness([sheet()], thickness)
    assert offset.check_thickness([sheet()], -0.2) == -0.2


@pytest.mark.parametrize("argv", [
    ["diagnose", "in.json", "--distance", "1", "--out", ""],
    ["render", "in.json", "--distance", "1", "--diagnostic", "cusp", "--out", " "],
    ["demo", "--out", ""],
    ["offset", "in.json", "--method", "elber", "--distance", "1", "-o", ""],
    ["convert", "in.blend", "-o", ""],
])
def test_an_empty_output_path_is_refused(argv, tmp_path):
    code, _, err = run_main(*argv)
    assert_one_line_refusal(code, err, "path (not empty)")
    assert list(tmp_path.iterdir()) == []


def test_clashing_and_non_ascii_names_give_distinct_recognisable_files(tmp_path):
    names = ["a b", "a_b", "é", "ü", "twin", "twin", "Twin", "elber.twin"]
    source = tmp_path / "in.json"
    entities = []
    for i, name in enumerate(names):
        s = sheet(name)
        s.points = s.points + [2.0 * i, 0, 0]
        entities.append(s)
    exchange.write(source, entities)
    code, _, err = run_main("diagnose", source, "--distance", "0.1", "--out", tmp_path / "d",
                            "--methods", "elber")
    assert code == 0, err
    report = json.loads((tmp_path / "d" / "report.json").read_text())
    meshes = [o["mesh"] for o in report["objects"]]
    assert len(set(m.lower() for m in meshes)) == len(meshes) == 2 * len(names)
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == sorted(meshes + ["report.json"])
    bases = {o["mesh"]: o["name"] for o in report["objects"] if o["role"] == "base"}
    assert bases == {"a_b.inspection.ply": "a b", "a_b.2.inspection.ply": "a_b",
                     "e.inspection.ply": "é", "u.inspection.ply": "ü",
                     "twin.inspection.ply": "twin", "twin.2.inspection.ply": "twin",
                     "Twin.3.inspection.ply": "Twin", "elber.twin.inspection.ply": "elber.twin"}
    offsets = [o["mesh"] for o in report["objects"] if o["role"] == "offset"]
    assert "elber.twin.offset.inspection.ply" in offsets  # (base "elber.twin" is another file)


def test_report_json_has_null_for_non_finite_figures():
    from offset_inspector.batch import inspect
    text = inspect.report_text({"a": float("inf"), "b": [np.float64("nan"), 1.5],
                                "c": {"d": -np.inf}})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(c)) == \
        {"a": None, "b": [None, 1.5], "c": {"d": None}}


def test_unique_names_are_distinct_ignoring_case():
    from offset_inspector.batch import inspect
    names = ["x.inspection.ply"] * 3 + ["X.inspection.ply", "x.2.inspection.ply"]
    got = inspect.unique_names(names)
    assert len({n.lower() for n in got}) == len(got)
    assert got[:3] == ["x.inspection.ply", "x.2.inspection.ply", "x.3.inspection.ply"]


def test_numpy_warnings_never_reach_the_user(tmp_path, monkeypatch):
    """A computation that overflows: warnings recorded, one line, exit 2; and a warning alone
    (a result that is still finite) is not printed either."""
    from offset_inspector.core import offset as offset_module

    def overflowing(*args, **kwargs):
        np.float64(1e300) * np.float64(1e300)
        raise ValueError("zero-size array to reduction operation maximum")
    source = tmp_path / "in.json"
    exchange.write(source, [sheet()])
    monkeypatch.setattr(offset_module, "offset", overflowing)
    code, _, err = run_main("offset", source, "--method", "elber", "--distance", "0.1",
                            "-o", tmp_path / "o.json")
    assert_one_line_refusal(code, err, "range of double precision",
                            "overflow encountered in scalar multiply")

    def warns_only(entities, *args, **kwargs):
        np.float64(1e300) * np.float64(1e300)
        return entities
    monkeypatch.setattr(offset_module, "offset", warns_only)
    code, out, err = run_main("offset", source, "--method", "elber", "--distance", "0.1",
                              "-o", tmp_path / "o.json")
    assert code == 0 and err == "" and "wrote 1 entities" in out

    def nan_result(entities, *args, **kwargs):
        entities[0].meta["certified_bound"] = float("nan")
        return entities
    monkeypatch.setattr(offset_module, "offset", nan_result)
    code, _, err = run_main("offset", source, "--method", "elber", "--distance", "0.1",
                            "-o", tmp_path / "o.json")
    assert_one_line_refusal(code, err, "entity 0: sheet: field 'meta' holds NaN",
                            "range of double precision", "scale them towards 1")


# ------------------------------------------------------------------ fuzzing the files

PATHS = []


def _paths(value, at=()):
    PATHS.append(at)
    children = value.items() if isinstance(value, dict) else \
        enumerate(value) if isinstance(value, list) else ()
    for key, child in children:
        _paths(child, at + (key,))


_paths(BASE_DOC)
PATHS = PATHS[1:]

odd_values = st.one_of(
    st.none(), st.booleans(), st.integers(-3, 10), st.just(10 ** 30),
    st.floats(allow_nan=False, allow_infinity=False), st.sampled_from([1e308, -1e308, 5e-324,
                                                                       1e-300, 0.0, -0.0]),
    st.text(max_size=3), st.lists(st.integers(0, 3), max_size=3),
    st.dictionaries(st.sampled_from(["kind", "x"]), st.integers(0, 2), max_size=1))


def _parent(doc, path):
    target = doc
    for key in path[:-1]:
        target = target[key]
    return target


def _scale(value, factor):
    if isinstance(value, list):
        return [_scale(v, factor) for v in value]
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return value * factor
    return value


@st.composite
def broken_files(draw):
    """The text of a valid file broken one or two ways: a field deleted, a value retyped,
    nested, enlarged (numbers scaled, a list grown), duplicated (an entity, a key), the text
    truncated or given a huge integer."""
    doc = json.loads(json.dumps(BASE_DOC))
    for _ in range(draw(st.integers(1, 2))):
        path = draw(st.sampled_from(PATHS))
        try:
            parent = _parent(doc, path)
            parent[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue
        how = draw(st.sampled_from(["delete", "retype", "nest", "scale", "grow", "duplicate"]))
        if how == "delete":
            del parent[path[-1]]
        elif how == "retype":
            parent[path[-1]] = draw(odd_values)
        elif how == "nest":
            for _ in range(draw(st.sampled_from([1, 2, 70]))):
                parent[path[-1]] = [parent[path[-1]]]
        elif how == "scale":
            parent[path[-1]] = _scale(parent[path[-1]],
                                      10.0 ** draw(st.sampled_from([-320, -200, -40, 40, 300])))
        elif how == "grow" and isinstance(parent[path[-1]], list) and parent[path[-1]]:
            parent[path[-1]] += [parent[path[-1]][-1]] * draw(st.integers(1, 6))
        elif how == "duplicate":
            doc["entities"].append(json.loads(json.dumps(doc["entities"][0])))
    text = json.dumps(doc)
    text_how = draw(st.sampled_from(["none", "none", "truncate", "huge integer", "duplicate key"]))
    if text_how == "truncate":
        text = text[:draw(st.integers(0, len(text) - 1))]
    elif text_how == "huge integer":
        at = draw(st.sampled_from([m for m in range(len(text)) if text[m] in "0123456789"]))
        text = text[:at] + "9" * 5000 + text[at:]
    elif text_how == "duplicate key":
        text = text.replace('"degree": [2, 1]', '"degree": [2, 1], "degree": [1, 1]', 1)
    return text


@settings(max_examples=int(os.environ.get("FUZZ_EXAMPLES", 150)))
@given(broken_files(), st.sampled_from(["elber", "independent"]))
def test_a_broken_file_is_offset_correctly_or_refused_in_one_line(text, method):
    with tempfile.TemporaryDirectory() as folder:
        offset_text(text, folder, method)


# ------------------------------------------------------------------ fuzzing command lines

WORDS = ["offset", "diagnose", "convert", "render", "--method", "elber", "pair", "exact",
         "--distance", "0.1", "-0", "1e400", "nan", "--distance-field", "--tolerance", "-1e-3",
         "--grid", "0x3", "3x", "--fit", "--no-trim", "--angle-tolerance", "--methods",
         "elber,,pair", "--diagnostic", "zebra", "--out", "-o", "", "--", "-h?", "IN", "FIELD",
         "DIR", "OUT", "--engine"]


@settings(max_examples=int(os.environ.get("FUZZ_EXAMPLES", 120)))
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=9))
def test_any_command_line_exits_0_or_2_with_one_line(words):
    with tempfile.TemporaryDirectory() as folder:
        folder = pathlib.Path(folder)
        exchange.write(folder / "in.json", [sheet()])
        exchange.write(folder / "d.json", [exchange.ScalarSpline(
            1, [0, 0, 1, 1], [0.05, 0.1], name="d")])
        names = {"IN": folder / "in.json", "FIELD": folder / "d.json", "DIR": folder / "dir",
                 "OUT": folder / "out.json"}
        argv = [str(names.get(w, w)) for w in words]
        if argv[0] == "render":  # (Blender's bpy stays out of this process: never a valid run)
            argv[1:1] = [str(folder / "missing.json")]
        before = sorted(p.name for p in folder.iterdir())
        code, out, err = run_main(*argv)
        assert code in (0, 2), (argv, code, err)
        assert "Traceback" not in err and "Warning" not in err, err
        if code == 2:
            assert_one_line_refusal(code, err)
            assert sorted(p.name for p in folder.iterdir()) == before, argv
        elif "-h" not in argv and "--help" not in argv:
            assert err == "", err
        assert not leftovers(folder)


# ------------------------------------------------------------------ file-system faults

def test_a_file_size_limit_leaves_no_partial_file(tmp_path):
    source, output = tmp_path / "in.json", tmp_path / "out.json"
    exchange.write(source, [sheet()])
    output.write_text("kept")  # an older result: stays whole when the new one cannot be written
    result = run_limited("RLIMIT_FSIZE", 500, "offset", source, "--method", "elber",
                         "--distance", "0.1", "-o", output)
    assert_refused(result, str(output), "cannot write", "File too large")
    assert output.read_text() == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json", "out.json"]
    # diagnose: a PLY beyond the limit; the new folder is removed, nothing half-written stays
    result = run_limited("RLIMIT_FSIZE", 3000, "diagnose", source, "--distance", "0.1",
                         "--out", tmp_path / "d", "--methods", "elber")
    assert_refused(result, "inspection.ply: cannot write", "File too large")
    assert not (tmp_path / "d").exists()


# A folder on a full file system: a small tmpfs mounted in a user and mount namespace of its
# own (`unshare --user --map-root-user --mount`: no root needed where unprivileged user
# namespaces are allowed, and nothing is mounted outside the test's process), filled up to the
# last block; the command runs and its folder is listed inside the namespace.
FULL_FOLDER = """
import json, os, subprocess, sys
folder, args = sys.argv[1], sys.argv[2:]
subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", folder], check=True)
with open(os.path.join(folder, "older.json"), "w") as older:
    older.write("kept")
filled = 0
try:
    with open(os.path.join(folder, "filler"), "wb", buffering=0) as filler:
        while True:
            filled += filler.write(bytes(4096))
except OSError:
    pass
result = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=120)
print(json.dumps({"returncode": result.returncode, "stdout": result.stdout,
                  "stderr": result.stderr, "entries": sorted(os.listdir(folder)),
                  "older": open(os.path.join(folder, "older.json")).read(), "filled": filled}))
"""


def run_in_full_folder(folder, *args):
    """(result of `python <repo> args` with `folder` a full tmpfs, its entries afterwards, the
    older file's text); pytest.skip, saying why, where no namespace or tmpfs can be made."""
    folder.mkdir()
    try:
        done = subprocess.run(["unshare", "--user", "--map-root-user", "--mount",
                               sys.executable, "-c", FULL_FOLDER, str(folder), str(REPO),
                               *map(str, args)], capture_output=True, text=True, timeout=180)
    except FileNotFoundError:
        pytest.skip("a full folder needs util-linux's unshare to mount a small tmpfs")
    if done.returncode != 0 or not done.stdout.strip():
        pytest.skip("a full folder needs a tmpfs in a user namespace, refused here: "
                    + " ".join(done.stderr.split())[-200:])
    outcome = json.loads(done.stdout)
    assert outcome["filled"] > 100000  # the file system was filled, up to about its 256 KB
    return (subprocess.CompletedProcess(args, outcome["returncode"], outcome["stdout"],
                                        outcome["stderr"]), outcome["entries"], outcome["older"])


def test_a_full_folder_leaves_the_older_file_and_no_partial_output(tmp_path):
    source, full = tmp_path / "in.json", tmp_path / "full"
    exchange.write(source, [sheet()])
    result, entries, older = run_in_full_folder(
        full, "offset", source, "--method", "elber", "--distance", "0.1",
        "-o", full / "older.json")
    assert_refused(result, "older.json: cannot write", "No space left on device")
    assert older == "kept" and entries == ["filler", "older.json"]
    # diagnose: the folder it made is removed again, no PLY or report half-written
    result, entries, _ = run_in_full_folder(
        tmp_path / "full2", "diagnose", source, "--distance", "0.1", "--out",
        tmp_path / "full2" / "report", "--methods", "elber")
    assert_refused(result, "No space left on device")
    assert "progress" not in result.stderr
    assert entries == ["filler", "older.json"]


def test_stdout_on_a_full_device_is_one_line_and_exit_2(tmp_path):
    source, output = tmp_path / "in.json", tmp_path / "out.json"
    exchange.write(source, [sheet()])
    with open("/dev/full", "w") as full:
        result = subprocess.run([sys.executable, str(REPO), "offset", source, "--method", "elber",
                                 "--distance", "0.1", "-o", output], stdout=full,
                                stderr=subprocess.PIPE, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stderr.splitlines() == [f"{PREFIX}cannot write to standard output: No space "
                                          "left on device"], result.stderr
    assert exchange.read(output)  # the result itself is whole


def test_the_real_entry_point_refuses_deep_nesting_in_one_line(tmp_path):
    source = tmp_path / "deep.json"
    source.write_text(ISSUE_CASES["points nested 100000"][0])
    assert_refused(run_command("offset", source, "--method", "elber", "--distance", "0.1",
                               "-o", tmp_path / "o.json"), "deep.json", "nested 100003 levels")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.json"]


HAS_BPY = subprocess.run([sys.executable, "-c", "import importlib.util as u; "
                          "exit(u.find_spec('bpy') is None)"]).returncode == 0


@pytest.mark.skipif(not HAS_BPY, reason="the bpy module is not installed")
def test_render_into_a_file_size_limit_is_one_line_and_leaves_nothing(tmp_path):
    """Blender writes the PNG (to a temporary .png, checked whole before it is renamed); its own
    console lines (headless: "EGL Error ...") stay off stderr."""
    source = tmp_path / "in.json"
    exchange.write(source, [sheet()])
    result = run_limited("RLIMIT_FSIZE", 60000, "render", source, "--distance", "0.1",
                         "--diagnostic", "cusp", "--methods", "elber", "--out",
                         tmp_path / "pictures")
    assert_refused(result, "cusp.input_surfaces.front.png: cannot write", "no whole picture")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.json"]


def test_diagnose_of_uniformly_tiny_weights_writes_a_strict_report(tmp_path):
    """Uniform weights of 1e-300 wrote Infinity into report.json (issue 18); they are scaled as
    they are read now, and the report is strict JSON whatever it holds."""
    source = tmp_path / "in.json"
    source.write_text(weights_times(1e-300))
    code, _, err = run_main("diagnose", source, "--distance", "0.1", "--out", tmp_path / "d",
                            "--methods", "elber")
    assert code == 0, err
    report = json.loads((tmp_path / "d" / "report.json").read_text(),
                        parse_constant=lambda literal: pytest.fail(literal))
    offset_record = next(o for o in report["objects"] if o["role"] == "offset")
    assert 0 <= offset_record["bound"] < 1e-2 and offset_record["max_offset_error"] < 1e-2
