"""pyiges's impeller (examples/impeller.igs: 277 trimmed faces, 247 on B-spline surfaces and 30 on
surfaces of revolution; millimetres) through `diagnose` and `render --views` as users run them,
with elber's offsets at 1 mm: diagnose writes an inspection mesh per face and per offset and
report.json with all 277 faces, each face's mesh area its exact trimmed area (Green's theorem
over its loops, test_step_file.trimmed_area) within 1 % - the trims are respected: 163 faces
keep less than 99 % of their untrimmed surface; render --views writes the four views' pictures,
index.html showing them and the same report.

Slow (marked `slow`; make test runs it): diagnose 65 s (and the areas 7 s) and render --views
130 s on this machine shared with other jobs (the trimmed tessellation and diagnostics of 554
objects, elber's offset of the part 20 s, the joins 12 s, four Workbench pictures 36 s)."""
import json
import pathlib
import struct

import pytest
from pyiges import examples

from offset_inspector.core.formats import iges

from ..core.formats.test_step_file import trimmed_area
from ..support import run_command
from .test_cli_cad import HAS_BPY

pytestmark = pytest.mark.slow
IMPELLER = pathlib.Path(examples.impeller)
NOTE = "offset_inspector: "


def run(*args):
    return run_command(*args, timeout=600)


def bases_of(report):
    return {o["name"]: o for o in report["objects"] if o["role"] == "base"}


def test_diagnose_reports_every_face_within_its_trims(tmp_path):
    pytest.importorskip("trimesh")
    out = tmp_path / "report"
    result = run("diagnose", IMPELLER, "--distance", "1", "--methods", "elber", "--out", out)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-1] == (f"{NOTE}554 inspection meshes and report.json "
                                              f"written to {out}")
    report = json.loads((out / "report.json").read_text())
    bases = bases_of(report)
    entities, _ = iges.read(IMPELLER)
    assert sorted(bases) == sorted(e.name for e in entities) and len(bases) == 277
    offsets = [o for o in report["objects"] if o["role"] == "offset"]
    assert len(offsets) == 277 and {o["method"] for o in offsets} == {"elber"}
    # elber's certificate (Elber-Cohen Sec. 3: a bound from the coefficients) on every offset of
    # the part, within the run's tolerance, and the painted error within it
    for o in offsets:
        assert o["bound_measure"] == "certified", o["name"]
        assert o["bound"] <= o["tolerance"], o["name"]
        assert o["max_offset_error"] <= o["tolerance"], o["name"]
    assert len(list(out.glob("*.inspection.ply"))) == 554
    cut = 0
    for entity in entities:  # Gauss-Legendre on 2 pieces of every span: 1e-8 of the total here
        area = trimmed_area(entity, spans=2, nodes=8)
        assert bases[entity.name]["surface_area"] == pytest.approx(area, rel=0.01)
        cut += area < 0.99 * trimmed_area(entity, untrimmed=True, spans=2, nodes=8)
    assert cut == 163


def png_size(path):
    """(width, height) of a PNG from its IHDR chunk."""
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.mark.skipif(not HAS_BPY, reason="render needs the bpy module, not installed")
def test_render_views_pictures_the_impeller_from_four_sides(tmp_path):
    pytest.importorskip("trimesh")
    out = tmp_path / "pictures"
    result = run("render", IMPELLER, "--distance", "1", "--methods", "elber", "--diagnostic",
                 "curvature", "--views", "--out", out)
    assert result.returncode == 0, result.stderr
    assert f"{NOTE}4 picture(s) and index.html written to {out}" in result.stdout
    names = [f"curvature.input_surfaces.{view}.png" for view in ("front", "back", "top",
                                                                   "below")]
    assert sorted(p.name for p in out.glob("*.png")) == sorted(names)
    pictures = [(out / name).read_bytes() for name in names]
    assert len(set(pictures)) == 4  # four different pictures
    assert all(png_size(out / name) == (960, 540) for name in names)
    index = (out / "index.html").read_text()
    assert all(name in index for name in names)
    assert len(bases_of(json.loads((out / "report.json").read_text()))) == 277
