"""The batch command writing CAD files (issue 12), as users run it: `convert IN -o OUT` and
`offset ... -o OUT` pick the writer by OUT's suffix (.json, .3dm, .igs / .iges, .stp / .step);
what is written reads back with the same numbers, in the input's unit; what a format cannot
hold (trimmed triangular Bezier pieces, curves in STEP) is a counted note on stderr naming why,
untrimmed triangles (the exact method's spline) are written exactly as degenerate tensor
patches, trimmed offsets keep their loops in IGES and STEP; a file with nothing to write is
refused in one line and not made."""
import os

import numpy as np
import pytest

from offset_inspector.core.formats import bpt, cad, exchange, iges
from offset_inspector.core.splines.triangular import (TriangularBezier, TrimPolynomial,
                                                     canonical_indices)

from ..conftest import TEAPOT
from ..core.formats.test_rhino_write import square_loop
from ..support import (assert_refused, assert_same_spline, assert_same_trims, random_curve,
                       run_command)

NOTE = "offset_inspector: "


@pytest.fixture(scope="module")
def teapot_json(tmp_path_factory):
    path = tmp_path_factory.mktemp("export") / "teapot.json"
    patches = bpt.read(TEAPOT)
    for patch in patches:
        patch.meta["units"] = "in"
    exchange.write(path, patches)
    return path, patches


@pytest.mark.parametrize("suffix", [".3dm", ".igs", ".IGES", ".stp", ".step"])
def test_convert_writes_the_format_of_the_output_suffix(tmp_path, teapot_json, suffix):
    path, patches = teapot_json
    out = tmp_path / f"teapot{suffix}"
    result = run_command("convert", path, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"{NOTE}wrote 32 entities to {out} (units: in)"
    assert result.stderr == ""
    read, report = cad.read(out)
    assert report == [] and len(read) == 32
    for written, back in zip(patches, read):
        assert_same_spline(written, back)
        assert back.meta["units"] == "in"


@pytest.mark.parametrize("suffix", [".3dm", ".igs", ".stp"])
def test_a_long_write_prints_a_progress_line_per_tenth(tmp_path, teapot_json, suffix):
    """(OFFSET_INSPECTOR_PROGRESS_AFTER=0: every run counts as long.) The writer's own progress
    (one call per entity) reaches stderr as at most one line per tenth, the last at 100 %."""
    path, _ = teapot_json
    out = tmp_path / f"teapot{suffix}"
    env = dict(os.environ, OFFSET_INSPECTOR_PROGRESS_AFTER="0")
    result = run_command("convert", path, "-o", out, env=env)
    assert result.returncode == 0, result.stderr
    writing = [line for line in result.stderr.splitlines()
               if line.startswith(f"{NOTE}progress: writing teapot{suffix}")]
    assert 5 <= len(writing) <= 11 and writing[-1].split("(")[1].startswith("100 %")


def test_what_a_format_cannot_hold_is_a_counted_note(tmp_path):
    trimmed = TriangularBezier(1, canonical_indices(1), np.eye(3), None,
                               [TrimPolynomial.canonical(1, [1.0, -0.5, 1.0])], "trimmed")
    curve = random_curve(np.random.default_rng(1), 3, True, dim=3)
    source = tmp_path / "mixed.json"
    exchange.write(source, [trimmed, curve, trimmed])
    out = tmp_path / "mixed.igs"
    result = run_command("convert", source, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == [
        f"{NOTE}{out}: skipped 2 x triangular_bezier: a trimmed triangular Bezier patch: IGES "
        "has no triangular patch entity and its trim (polynomial inequalities on the triangle) "
        "no exact (u, v) curve loops; not converted",
        f"{NOTE}{out}: the entities have no units in their meta: the IGES file says metres (M)"]
    assert "wrote 1 entities" in result.stdout
    (back,), _ = iges.read(out)
    assert_same_spline(curve, back)
    step_out = tmp_path / "mixed.stp"  # STEP takes the curve too (a GEOMETRIC_CURVE_SET)
    result = run_command("convert", source, "-o", step_out)
    assert result.returncode == 0, result.stderr
    assert "wrote 1 entities" in result.stdout and "skipped 2 x triangular_bezier" in result.stderr
    only_triangles = tmp_path / "triangles.json"
    exchange.write(only_triangles, [trimmed, trimmed])
    refused = tmp_path / "nothing.stp"
    assert_refused(run_command("convert", only_triangles, "-o", refused),
                   "nothing to write as STEP", "triangular_bezier")
    assert not refused.exists()


def test_the_exact_method_s_untrimmed_triangles_go_to_step_exactly(tmp_path):
    """offset --method exact -o OUT.stp: the spline's (untrimmed) quadratic triangles and the
    untrimmed pieces as degenerate tensor patches (the same numbers as tensor_patch of the JSON
    results), the trimmed pieces counted in a note."""
    patch = bpt.read(TEAPOT)[0]
    source = tmp_path / "patch.json"
    exchange.write(source, [patch])
    arguments = ("offset", source, "--method", "exact", "--distance", "0.05", "--grid", "2x2")
    assert run_command(*arguments, "-o", tmp_path / "exact.json").returncode == 0
    results = exchange.read(tmp_path / "exact.json")
    out = tmp_path / "exact.stp"
    result = run_command(*arguments, "-o", out)
    assert result.returncode == 0, result.stderr
    untrimmed = [e for e in results if e.kind == "triangular_bezier" and not e.trim]
    trimmed = [e for e in results if e.kind == "triangular_bezier" and e.trim]
    assert untrimmed and f"wrote {len(untrimmed)} entities" in result.stdout
    assert (f"skipped {len(trimmed)} x triangular_bezier" in result.stderr) == bool(trimmed)
    read, _ = cad.read(out)
    assert len(read) == len(untrimmed)
    for triangle, back in zip(untrimmed, read):
        assert_same_spline(triangle.tensor_patch(), back)


@pytest.mark.parametrize("suffix", [".igs", ".stp"])
def test_offset_writes_trimmed_results_in_the_input_s_unit(tmp_path, suffix):
    patch = bpt.read(TEAPOT)[0]
    patch.trims = [square_loop(0.1, 0.9)]
    source = tmp_path / "patch.igs"
    iges.write(source, [patch], "mm")
    out = tmp_path / f"offset{suffix}"
    result = run_command("offset", source, "--method", "elber", "--distance", "0.05",
                         "-o", out)
    assert result.returncode == 0, result.stderr
    json_out = tmp_path / "offset.json"
    assert run_command("offset", source, "--method", "elber", "--distance", "0.05",
                       "-o", json_out).returncode == 0
    expected = exchange.read(json_out)
    read, report = cad.read(out)
    assert report == [] and len(read) == len(expected) >= 1
    for written, back in zip(expected, read):
        assert_same_spline(written, back)
        assert_same_trims(written, back)
        assert back.meta["units"] == "mm"
    assert read[0].trims and expected[0].meta["trims_from_source"]
