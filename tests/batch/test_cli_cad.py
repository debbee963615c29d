"""CAD files through the batch command as users run it (`python <repo> SUB ...`): convert of
IGES (pyiges's impeller, SolidWorks), Rhino .3dm (written here by rhino3dm) and STEP (written
by OpenCASCADE: when installed, and its analytic solids of tests/data) to the exchange format,
the report lines as notes on stderr, offset / diagnose taking a CAD file directly, progress
lines of the read, no bpy needed, and truncated or corrupted files refused in one line with
nothing written."""
import json
import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import rhino3dm as r
from pyiges import examples

from offset_inspector.core.formats import exchange, iges, rhino

from ..conftest import ROOT
from ..support import add_3dm_object, assert_refused, run_command

IMPELLER = pathlib.Path(examples.impeller)
NOTE = "offset_inspector: "


def run(*args, env=None):
    return run_command(*args, env=env, timeout=180)


def same_spline(a, b):
    assert a.degree == b.degree
    knots_a = a.knots if isinstance(a.knots, tuple) else (a.knots,)
    knots_b = b.knots if isinstance(b.knots, tuple) else (b.knots,)
    assert all(np.array_equal(x, y) for x, y in zip(knots_a, knots_b, strict=True))
    assert np.array_equal(a.points, b.points)
    assert (a.weights is None) == (b.weights is None)
    if a.weights is not None:
        assert np.array_equal(a.weights, b.weights)


def same_entities(read, back):
    assert [e.name for e in back] == [e.name for e in read]
    for a, b in zip(read, back, strict=True):
        assert a.kind == b.kind
        same_spline(a, b)
        loops_a, loops_b = getattr(a, "trims", None) or [], getattr(b, "trims", None) or []
        assert len(loops_a) == len(loops_b)
        for la, lb in zip(loops_a, loops_b, strict=True):
            assert len(la) == len(lb)
            for ca, cb in zip(la, lb, strict=True):
                same_spline(ca, cb)
        assert b.meta == json.loads(json.dumps(a.meta))


@pytest.fixture(scope="module")
def impeller_json(tmp_path_factory):
    out = tmp_path_factory.mktemp("impeller") / "impeller.json"
    env = dict(os.environ, OFFSET_INSPECTOR_PROGRESS_AFTER="0")
    return run("convert", IMPELLER, "-o", out, env=env), out


def test_the_impeller_converts_with_its_trims_and_its_report(impeller_json):
    result, out = impeller_json
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [f"{NOTE}wrote 277 entities to {out} (units: mm)"]
    notes = [line for line in result.stderr.splitlines() if "progress" not in line]
    read, report = iges.read(IMPELLER)
    assert notes == [f"{NOTE}{IMPELLER}: {line}" for line in report]
    assert any("skipped 1 x entity 314 (color definition)" in line for line in notes)
    assert json.loads(out.read_text())["version"] == 2
    back = exchange.read(out)
    assert len(back) == 277 and all(e.kind == "bspline_surface" and e.trims for e in back)
    assert sum(len(loop) for e in back for loop in e.trims) == sum(
        len(loop) for e in read for loop in e.trims)
    same_entities(read, back)
    assert {(e.meta["units"], e.meta["unit_scale"]) for e in back} == {("mm", 0.001)}


def test_a_long_read_prints_a_progress_line_per_tenth(impeller_json):
    """(OFFSET_INSPECTOR_PROGRESS_AFTER=0: every run counts as long.)"""
    result, _ = impeller_json
    progress = [line for line in result.stderr.splitlines() if "progress" in line]
    assert progress and all(line.startswith(f"{NOTE}progress: reading impeller.igs")
                            for line in progress)
    assert 5 <= len(progress) <= 11 and progress[-1].split("(")[1].startswith("100 %")


def test_a_short_read_prints_no_progress(tmp_path, small_3dm):
    path, _ = small_3dm
    result = run("convert", path, "-o", tmp_path / "out.json")
    assert result.returncode == 0 and "progress" not in result.stderr


def test_convert_of_a_cad_file_needs_no_bpy(tmp_path, small_3dm):
    path, _ = small_3dm
    check = textwrap.dedent(f"""
        import runpy, sys
        sys.modules["bpy"] = None  # importing bpy fails
        main = runpy.run_path({str(ROOT / "__main__.py")!r}, run_name="not_main")
        main["load_package"]()
        from offset_inspector.batch import cli
        for path in ({str(IMPELLER)!r}, {str(path)!r}):
            code = cli.main(["convert", path, "-o", {str(tmp_path / "x.json")!r}])
            assert code == 0, code
    """)
    result = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr


@pytest.fixture(scope="module")
def small_3dm(tmp_path_factory):
    """A .3dm written by rhino3dm: a disc (a plane face trimmed by a circle), a sphere, a
    circle and a point (not geometry the engine reads)."""
    path = tmp_path_factory.mktemp("rhino") / "Small.3DM"  # the suffix in any case
    model = r.File3dm()
    model.Settings.ModelUnitSystem = r.UnitSystem.Millimeters
    circle = r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0.5, 0.5, 0), 0.25))
    add_3dm_object(model, r.Brep.CreateTrimmedPlane(r.Plane.WorldXY(), circle), "disc")
    add_3dm_object(model, r.Sphere(r.Point3d(1, 2, 3), 2.0).ToNurbsSurface(), "sphere")
    add_3dm_object(model, circle, "circle")
    model.Objects.AddPoint(r.Point3d(1, 1, 1))
    assert model.Write(str(path), 8)
    return path, rhino.read(path)


def test_a_rhino_file_converts(tmp_path, small_3dm):
    path, (read, report) = small_3dm
    out = tmp_path / "small.json"
    result = run("convert", path, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == [f"{NOTE}{path}: {line}" for line in report]
    back = exchange.read(out)
    assert [e.kind for e in back] == ["bspline_surface", "bspline_surface", "bspline_curve"]
    assert back[0].trims and back[0].meta["units"] == "mm"
    same_entities(read, back)


def test_offset_takes_a_cad_file(tmp_path, small_3dm):
    path, _ = small_3dm
    out = tmp_path / "offset.json"
    result = run("offset", path, "--method", "elber", "--distance", "0.05", "-o", out)
    assert result.returncode == 0, result.stderr
    results = {e.name: e for e in exchange.read(out)}
    assert set(results) == {"disc.face0.offset", "sphere.offset", "circle.offset"}
    assert np.allclose(results["disc.face0.offset"].points[..., 2], 0.05)


def test_diagnose_takes_a_cad_file(tmp_path, small_3dm):
    pytest.importorskip("trimesh")
    path, _ = small_3dm
    result = run("diagnose", path, "--distance", "0.05", "--methods", "elber",
                 "--out", tmp_path / "d")
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "d" / "report.json").read_text())
    assert {o["name"] for o in report["objects"]} >= {"disc.face0", "sphere"}


def test_a_step_file_written_by_opencascade_converts(tmp_path):
    pytest.importorskip("OCP", reason="OpenCASCADE (cadquery-ocp, bench/requirements-bench.txt)"
                                      " writes this test's STEP file")
    from offset_inspector.core.formats import bpt, step

    from ..conftest import TEAPOT
    from ..core.formats.test_step import face, occ_surface, write_step
    patches = bpt.read(TEAPOT)[:4]
    path = write_step(tmp_path / "teapot.STEP", [face(occ_surface(p)) for p in patches])
    out = tmp_path / "teapot.json"
    result = run("convert", path, "-o", out)
    assert result.returncode == 0, result.stderr
    back = exchange.read(out)
    same_entities(step.read(path)[0], back)
    for a, b in zip(patches, back, strict=True):
        assert np.array_equal(a.points, b.points)
    assert back[0].meta["units"] == "mm"


def test_a_step_wire_converts_to_named_curves(tmp_path):
    """OpenCASCADE's wire of tests/data (two B-spline edges, one rational) converts to two
    exchange curves, named and in the file's millimetres, as the reader gives them."""
    from offset_inspector.core.formats import step

    from ..core.formats.test_step_curves import WIRE_STEP
    out = tmp_path / "wire.json"
    result = run("convert", WIRE_STEP, "-o", out)
    assert result.returncode == 0, result.stderr
    back = exchange.read(out)
    read, _ = step.read(WIRE_STEP)
    same_entities(read, back)
    assert [e.kind for e in back] == ["bspline_curve", "bspline_curve"]
    assert {e.meta["units"] for e in back} == {"mm"}


def test_analytic_step_faces_convert_and_offset(tmp_path):
    """OpenCASCADE's box with a hole, cones, spheres, a torus and a cylinder sector
    (tests/data/analytic_occ.stp, every machine): convert writes every face as an exact rational
    NURBS with its trims and no note; offset --method elber takes the file itself."""
    from offset_inspector.core.formats import step
    source = ROOT / "tests" / "data" / "analytic_occ.stp"
    out = tmp_path / "analytic.json"
    result = run("convert", source, "-o", out)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    read, _ = step.read(source)
    back = exchange.read(out)
    assert result.stdout.splitlines() == [f"{NOTE}wrote {len(read)} entities to {out} "
                                          "(units: mm)"]
    same_entities(read, back)
    assert all("converted_from" in e.meta for e in back)
    offsets = tmp_path / "offsets.json"
    result = run("offset", source, "--method", "elber", "--distance", "1", "-o", offsets)
    assert result.returncode == 0, result.stderr
    results = exchange.read(offsets)
    assert len(results) == len(read)
    # the offsets keep their bases' parameters: the trims carried over
    assert [bool(getattr(e, "trims", None)) for e in results] == [
        bool(getattr(e, "trims", None)) for e in read]


def truncated(source, target, fraction=0.5):
    data = pathlib.Path(source).read_bytes()
    target.write_bytes(data[:int(len(data) * fraction)])
    return target


BAD_FILES = {
    "truncated IGES": (lambda tmp, rh: _cut_iges(tmp / "cut.igs"), ["cut.igs", "truncated"]),
    "IGES cut inside a line": (lambda tmp, rh: truncated(IMPELLER, tmp / "half.igs"),
                               ["half.igs", "not an IGES file"]),
    "IGES with a corrupted line": (
        lambda tmp, rh: _corrupt_iges(tmp / "bad.iges"), ["bad.iges", "section letter"]),
    "not IGES": (lambda tmp, rh: _write(tmp / "text.IGS", "hello\n"), ["text.IGS", "not"]),
    "truncated .3dm": (lambda tmp, rh: truncated(rh, tmp / "cut.3dm", 0.3),
                       ["cut.3dm", "truncated or corrupted"]),
    "not .3dm": (lambda tmp, rh: _write(tmp / "text.3dm", "3D Geometry File Format\n"),
                 ["text.3dm"]),
    "not STEP": (lambda tmp, rh: _write(tmp / "text.stp", "hello\n"), ["text.stp"]),
    "truncated STEP": (lambda tmp, rh: _write(
        tmp / "cut.step", "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1=CARTESIAN_POINT('',(0.,"),
        ["cut.step"]),
    "empty STEP": (lambda tmp, rh: _write(tmp / "empty.step", ""), ["empty.step"]),
    "missing file": (lambda tmp, rh: tmp / "none.igs", ["none.igs", "no such file"]),
}


def _write(path, text):
    path.write_text(text)
    return path


def _cut_iges(path):
    lines = IMPELLER.read_text(encoding="latin-1").splitlines(keepends=True)
    path.write_text("".join(lines[:len(lines) // 2]), encoding="latin-1")
    return path


def _corrupt_iges(path):
    lines = IMPELLER.read_text(encoding="latin-1").splitlines(keepends=True)
    lines[len(lines) // 2] = "garbage\n"
    path.write_text("".join(lines), encoding="latin-1")
    return path


@pytest.mark.parametrize("case", sorted(BAD_FILES))
@pytest.mark.parametrize("command", ["convert", "offset"])
def test_bad_cad_files_are_refused_in_one_line(tmp_path, small_3dm, case, command):
    make, pieces = BAD_FILES[case]
    path = make(tmp_path, small_3dm[0])
    out = tmp_path / "out.json"
    extra = ["--method", "elber", "--distance", "1"] if command == "offset" else []
    result = run(command, path, *extra, "-o", out)
    assert_refused(result, *pieces)
    assert not out.exists() and result.stdout == ""


HAS_BPY = subprocess.run([sys.executable, "-c", "import importlib.util as u; "
                          "exit(u.find_spec('bpy') is None)"]).returncode == 0


@pytest.mark.skipif(not HAS_BPY, reason="render needs the bpy module, not installed")
def test_render_takes_a_cad_file(tmp_path, small_3dm):
    pytest.importorskip("trimesh")
    path, _ = small_3dm
    out = tmp_path / "pictures"
    result = run("render", path, "--distance", "0.05", "--diagnostic", "cusp", "--methods",
                 "elber", "--out", out)
    assert result.returncode == 0, result.stderr
    assert list(out.glob("cusp.*.png")) and (out / "index.html").exists()
