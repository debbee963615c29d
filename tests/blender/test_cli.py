"""The batch command's refusals as users meet them: `python <repo> SUB ...` in a subprocess.

Bad input exits 2 with one line "offset_inspector: <reason>" on stderr, no traceback, and no
output folder left behind that was not there before (batch.inputs.new_output_folder); render
with Cycles writes its picture and index.html.
"""
import struct
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from ..conftest import ROOT
from ..support import assert_refused, png_pixels, run_command


def run(*args, cwd=None):
    return run_command(*args, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.models import primitives
    from offset_inspector.core.splines import triangular
    from offset_inspector.core.splines.bspline import BSplineSurface
    folder = tmp_path_factory.mktemp("inputs")
    corners = np.array([[[0, 0, 0], [0, 3, 0.5]], [[2, 0, 0], [2, 3, 0.5]]], float)
    sheet = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), corners, name="sheet")
    exchange.write(folder / "flat.json", [sheet])  # bounding-box diagonal sqrt(13.25) = 3.64
    huge = BSplineSurface((1, 1), sheet.knots, 1e200 * corners, name="huge")
    exchange.write(folder / "huge.json", [huge])
    exchange.write(folder / "torus.json", [primitives.torus(2.0, 0.5)])
    # a triangular patch: elber and independent offset B-spline surfaces only, pair needs two
    triangle = triangular.TriangularBezier(1, [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                                           [[0, 0, 0], [1, 0, 0], [0, 1, 0.2]], name="tri")
    exchange.write(folder / "triangle.json", [triangle])
    field = exchange.ScalarSpline((1, 1), sheet.knots, [[1.0, 2.0], [1.0, 1e200]], name="d")
    exchange.write(folder / "field.json", [field])
    return folder


ABSURD = ["absurd for this model", "3.64", "at most 1e+06 x the diagonal"]


@pytest.mark.parametrize("command", ["diagnose", "render", "offset"])
@pytest.mark.parametrize("distance", ["1e200", "-4e6"])
def test_a_distance_absurd_for_the_model_is_refused(inputs, tmp_path, command, distance):
    # 1e200 overflowed in elber's certificate (d ** 2) with a traceback and exit 1
    out = tmp_path / "out"
    tail = {"diagnose": ["--out", out], "offset": ["--method", "elber", "-o", out],
            "render": ["--diagnostic", "cusp", "--out", out]}[command]
    result = run(command, inputs / "flat.json", "--distance", distance, *tail)
    assert_refused(result, f"distance {float(distance):g}", *ABSURD)
    assert not out.exists()


@pytest.mark.parametrize("distance", ["3e6", "-5e-1"])  # -5e-1: a negative number, no option
def test_a_distance_within_a_million_diagonals_is_computed(inputs, tmp_path, distance):
    out = tmp_path / "out.json"
    result = run("offset", inputs / "flat.json", "--method", "independent", "--distance",
                 distance, "-o", out)
    assert result.returncode == 0, result.stderr
    assert out.is_file()


def test_an_absurd_distance_field_and_an_absurd_model_are_refused(inputs, tmp_path):
    out = tmp_path / "out.json"
    assert_refused(run("offset", inputs / "flat.json", "--method", "elber",
                       "--distance-field", inputs / "field.json", "-o", out),
                   "field.json: distance field value 1e+200", *ABSURD)
    assert_refused(run("diagnose", inputs / "huge.json", "--distance", "1", "--out", out),
                   "the model is too large", "3.64e+200", "scale it down")
    assert not out.exists()


def test_render_with_every_method_refused_makes_no_folder(inputs, tmp_path):
    out = tmp_path / "new" / "out"
    assert_refused(run("render", inputs / "triangle.json", "--distance", "0.1", "--diagnostic",
                       "offset_error", "--out", out),
                   "no offset to show", "every method refused", "tri")
    assert not (tmp_path / "new").exists()


def test_diagnose_without_trimesh_is_one_line_and_makes_no_folder(inputs, tmp_path):
    out = tmp_path / "out"
    # trimesh unimportable in a fresh interpreter (None in sys.modules: import raises ImportError)
    check = textwrap.dedent(f"""
        import runpy, sys
        sys.modules["trimesh"] = None
        main = runpy.run_path({str(ROOT / "__main__.py")!r}, run_name="not_main")
        main["load_package"]()
        from offset_inspector.batch import cli
        sys.exit(cli.main(["diagnose", {str(inputs / "torus.json")!r}, "--distance", "0.1",
                           "--out", {str(out)!r}]))
    """)
    result = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                            timeout=60)
    assert_refused(result, "trimesh is needed for diagnose", "pip install trimesh",
                   "install", "extension")
    assert not out.exists()


def test_a_file_system_error_is_one_line_and_removes_only_what_the_command_wrote(inputs,
                                                                                  tmp_path):
    # a folder where report.json should go: writing it fails once the meshes are written
    out = tmp_path / "out"
    (out / "report.json").mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    assert_refused(run("diagnose", inputs / "flat.json", "--distance", "0.5", "--out", out),
                   str(out / "report.json"), "Is a directory")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "report.json"]
    assert (out / "notes.txt").read_text() == "mine" and (out / "report.json").is_dir()


def test_an_output_file_that_is_a_folder_or_under_a_file_is_one_line(inputs, tmp_path):
    assert_refused(run("offset", inputs / "flat.json", "--method", "elber", "--distance", "0.5",
                       "-o", tmp_path), str(tmp_path), "directory")
    blocker = tmp_path / "file"
    blocker.write_text("")
    # offset says what the system said; diagnose checks its output folder before the work
    for args, says in ((["offset", inputs / "flat.json", "--method", "elber", "--distance", "0.5",
                         "-o", blocker / "out.json"], "Not a directory"),
                       (["diagnose", inputs / "flat.json", "--distance", "0.5", "--out",
                         blocker / "d"], "cannot create the output folder")):
        assert_refused(run(*args), str(blocker), says)
    assert blocker.read_text() == "" and sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_new_output_folder_removes_what_it_made_on_failure(tmp_path):
    from offset_inspector.batch import inputs
    made = tmp_path / "a" / "b"
    with pytest.raises(OSError):
        with inputs.new_output_folder(made) as folder:
            assert folder == made and folder.is_dir()
            (folder / "half.ply").write_bytes(b"ply")
            raise OSError(28, "No space left on device")
    assert list(tmp_path.iterdir()) == []  # "a", the first missing folder, is gone
    kept = tmp_path / "kept"
    (kept / "old").mkdir(parents=True)
    (kept / "old.json").write_text("{}")
    with pytest.raises(KeyboardInterrupt):
        with inputs.new_output_folder(kept) as folder:
            (folder / "new.png").write_bytes(b"png")
            (folder / "new").mkdir()
            raise KeyboardInterrupt
    assert sorted(p.name for p in kept.iterdir()) == ["old", "old.json"]
    with inputs.new_output_folder(kept) as folder:  # success keeps everything
        (folder / "new.png").write_bytes(b"png")
    assert sorted(p.name for p in kept.iterdir()) == ["new.png", "old", "old.json"]


@pytest.mark.parametrize("error, pieces", [
    (OverflowError(34, "Numerical result out of range"), ["floating-point range", "too large"]),
    (FloatingPointError("overflow encountered in multiply"), ["floating-point range"]),
    (MemoryError(), ["out of memory"]),
    (PermissionError(13, "Permission denied", "/srv/out.json"),
     ["/srv/out.json: Permission denied"]),
])
def test_last_net_turns_numeric_memory_and_file_errors_into_one_line(monkeypatch, capsys,
                                                                       error, pieces):
    # a subcommand raising what the checks did not foresee (the command table is cli's own)
    from offset_inspector.batch import cli

    def failing(args):
        raise error

    monkeypatch.setitem(cli.COMMANDS, "demo", failing)
    assert cli.main(["demo", "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("offset_inspector: ")
    assert all(p in err for p in pieces), err


@pytest.mark.parametrize("error", [TypeError("bug"), AttributeError("bug"), KeyError("bug")])
def test_programming_errors_keep_their_traceback(monkeypatch, error):
    from offset_inspector.batch import cli

    def failing(args):
        raise error

    monkeypatch.setitem(cli.COMMANDS, "demo", failing)
    with pytest.raises(type(error)):
        cli.main(["demo", "--out", "unused"])


def png_size(path):
    """(width, height) from a PNG's IHDR chunk."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def test_render_with_cycles_writes_the_picture_and_the_index(inputs, tmp_path):
    # one picture (the torus's cusp, front view) at the batch's fixed 960 x 540: about 4 s
    out = tmp_path / "out"
    result = run("render", inputs / "torus.json", "--distance", "-0.6", "--diagnostic", "cusp",
                 "--engine", "cycles", "--out", out)
    assert result.returncode == 0, result.stderr[-3000:]
    pictures = sorted(out.glob("*.png"))
    assert [p.name for p in pictures] == ["cusp.input_surfaces.front.png"]
    assert png_size(pictures[0]) == (960, 540)
    pixels = png_pixels(pictures[0])
    assert pixels[..., :3].std() > 0.05  # not blank
    # the torus is painted: d * kappa = 1.2 everywhere is light red in the diverging map
    model = pixels[:int(0.7 * 540)]
    reddish = (model[..., 0] > model[..., 2] + 0.03) & (model[..., 0] > 0.4)
    assert reddish.mean() > 0.05
    index = (out / "index.html").read_text()
    assert f'<img src="{pictures[0].name}"' in index and "oi_cusp" in index


def test_diagnose_runs_the_methods_asked_for_exact_included(inputs, tmp_path):
    """--methods elber,exact: the report lists those two; the exact offsets (Bastl et al.: of
    the quadratic spline approximating the sheet) are records of their own, measured against
    the sheet's exact offset S + d N: a plane's quadratic spline is the plane itself, so its
    exact offsets are within rounding of the sheet's."""
    import json
    out = tmp_path / "report"
    result = run("diagnose", str(inputs / "flat.json"), "--distance", "0.2", "--out", str(out),
                 "--methods", "exact,elber")
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["methods"] == {"exact": "ran", "elber": "ran"}
    exact = [o for o in report["objects"] if o["method"] == "exact"]
    assert exact and all(o["role"] == "offset" and o["source"] == ["sheet"] for o in exact)
    assert all((out / o["mesh"]).stat().st_size > 0 for o in exact)
    assert max(o["max_offset_error"] for o in exact) < 1e-9
    assert {o["method"] for o in report["objects"]} == {None, "exact", "elber"}
