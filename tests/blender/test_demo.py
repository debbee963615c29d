"""`python <repo> demo --out DIR` in a fresh process: a non-blank picture of bottle and torus,
the tour's pictures with their legends and figures; a failing part of the tour is reported."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

from ..support import png_pixels

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """(output folder, summary printed by the command) of one demo run in a fresh process."""
    out = tmp_path_factory.mktemp("demo") / "new" / "folder"  # made on the way
    done = subprocess.run([sys.executable, str(ROOT), "demo", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    summary_line = [line for line in done.stdout.splitlines() if "demo written to" in line][-1]
    keep = os.environ.get("OI_DEMO_OUTPUTS")
    if keep:  # `make test`: every version's demo kept for test_same_demo_on_every_tested_blender
        import bpy
        kept = pathlib.Path(keep) / version_name(bpy.app.version)
        shutil.rmtree(kept, ignore_errors=True)
        shutil.copytree(out, kept)
    return out, json.loads(summary_line[summary_line.index("{"):])


def version_name(version):
    return ".".join(map(str, version))


@pytest.fixture(scope="module")
def picture(demo_run):
    """The demo's PNG as (height, width, 4) sRGB floats, top row first."""
    out, summary = demo_run
    path = out / "demo.png"
    assert pathlib.Path(summary["png"]) == path.resolve()
    assert path.is_file() and path.stat().st_size > 10_000
    return png_pixels(path)


def test_summary_names_the_meshes_and_the_g1_join(demo_run):
    _, summary = demo_run
    assert summary["objects"] == ["Body", "Shoulder", "Torus (converted)"]
    assert summary["vertices"] > 1000 and summary["faces"] > 1000
    join = summary["bottle_join"]
    assert join["gap"] == 0.0 and join["max_normal_angle_rad"] < 1e-9
    assert join["cross_derivative_ratio"] == pytest.approx([1.5, 1.5], rel=1e-12)
    assert 0.0 <= summary["torus_conversion_error"] < 1e-5  # docs/DESIGN.md: 1e-5 of the diagonal


def background_mask(picture):
    """Pixels within 2/255 of the most common colour: the background (Workbench dithers)."""
    rgb = np.round(picture[..., :3] * 255).astype(int)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    values, counts = np.unique(keys, return_counts=True)
    background = values[np.argmax(counts)]
    colour = np.array([(background >> 16) & 255, (background >> 8) & 255, background & 255])
    return np.abs(rgb - colour).max(axis=-1) <= 2


def test_picture_has_the_requested_size_and_is_opaque(picture):
    assert picture.shape == (540, 960, 4)
    assert np.all(picture[..., 3] == 1.0)


def test_objects_cover_a_reasonable_part_of_the_picture_and_stay_in_frame(picture):
    background = background_mask(picture)
    covered = 1.0 - background.mean()
    assert 0.1 < covered < 0.8
    border = np.concatenate([background[0], background[-1], background[:, 0], background[:, -1]])
    assert border.all(), "an object touches the edge of the picture"


def test_bottle_blues_and_torus_orange_are_both_there_with_shading(picture):
    above = picture[:int(0.75 * len(picture))]  # above the caption's panel
    rgb = above[..., :3][~background_mask(above)]
    blue = (rgb[:, 2] > rgb[:, 0] + 0.15)
    orange = (rgb[:, 0] > rgb[:, 2] + 0.2) & (rgb[:, 0] > rgb[:, 1])
    assert blue.mean() > 0.3 and orange.mean() > 0.1
    distinct = len(np.unique(np.round(rgb * 255).astype(int), axis=0))
    assert distinct > 200, "flat colours: no lighting"


TOUR = ["pair", "elber", "exact", "torus_cusps"]


@pytest.fixture(scope="module")
def report(demo_run):
    out, summary = demo_run
    path = out / "report.json"
    assert pathlib.Path(summary["report"]) == path.resolve()
    return json.loads(path.read_text())


def test_report_has_every_part_of_the_tour_with_its_picture_and_no_failure(demo_run, report):
    out, summary = demo_run
    assert list(report["parts"]) == TOUR == list(summary["parts"])
    assert report["default_scene"]["objects"] == summary["objects"]
    assert summary["failed"] == {} and report["failed"] == {}
    for name, entry in report["parts"].items():
        assert set(entry) & {"failed", "skipped"} == set(), name
        png = (out / "tour" / f"{name}.png").resolve()
        assert pathlib.Path(entry["png"]) == png == pathlib.Path(summary["parts"][name])
        assert png.stat().st_size > 10_000, name


def test_demo_and_tour_pictures_carry_a_legend_below_the_objects(report):
    """Every picture, demo.png too, has bridge.legend's dark panel at the bottom centre with
    light text (the caption, the scale's words) and a colour bar or colour boxes in it."""
    pictures = {"demo": report["default_scene"]["png"],
                **{name: entry["png"] for name, entry in report["parts"].items()}}
    for name, png in pictures.items():
        picture = png_pixels(png)
        assert picture.shape == (540, 960, 4), name
        band = picture[int(0.8 * 540):int(0.98 * 540), int(0.22 * 960):int(0.78 * 960), :3]
        # dark (lit by the studio light: Workbench) around its text, bar and boxes
        assert (band.max(axis=-1) < 0.35).mean() > 0.5, f"{name}: no dark legend panel"
        text = band.min(axis=-1) > 0.6          # light legend text on the dark panel
        assert text.sum() > 200, f"{name}: no legend text"
        saturation = band.max(axis=-1) - band.min(axis=-1)
        assert (saturation > 0.25).sum() > 500, f"{name}: no colour bar or boxes"
        background = background_mask(picture)
        border = np.concatenate([background[0], background[:, 0], background[:, -1]])
        assert border.mean() > 0.97, f"{name}: an object touches the edge of the picture"


def test_torus_shells_fold_as_the_curvatures_say(report):
    torus = report["parts"]["torus_cusps"]
    major, minor = torus["major"], torus["minor"]
    inside, beyond, outwards = torus["thicknesses"].values()
    assert inside["cusp_vertex_fraction"] == 0.0 and inside["max_cusp"] < 1.0
    assert beyond["cusp_vertex_fraction"] == 1.0
    assert 0.0 < outwards["cusp_vertex_fraction"] < 0.5
    # outwards the ring curvature -cos t / (R + r cos t) peaks at the inner equator: d / (R - r)
    d_outwards = float(list(torus["thicknesses"])[-1])
    assert outwards["max_cusp"] == pytest.approx(d_outwards / (major - minor), rel=1e-9)
    # areas of the offset layer itself (as report.json of the batch): three quarters of a torus
    # of tube radius |r + d| inside the tube, folded all over beyond its radius, nowhere inside
    for figures, d in zip((inside, beyond), map(float, torus["thicknesses"])):
        area = 0.75 * 4 * np.pi ** 2 * major * abs(minor + d)
        assert figures["surface_area"] == pytest.approx(area, rel=0.01)
    assert inside["cusp_area"] == 0.0 and beyond["cusp_area"] == beyond["surface_area"]
    assert 0.0 < outwards["cusp_area"] < 0.5 * outwards["surface_area"]


def test_pair_offsets_close_the_join_that_baselines_open(report):
    methods = report["parts"]["pair"]["methods"]
    assert list(methods) == ["pair", "independent", "farouki", "hoschek"]
    assert methods["pair"]["max_gap"] < 1e-9 and methods["pair"]["max_crease_deg"] < 1e-6
    for name, figures in methods.items():
        if name != "pair":
            assert figures["max_crease_deg"] > methods["pair"]["max_crease_deg"]
    # the crease scale (core.inspection.scales): log from 1e-4 of the pair method's 1 degree:
    # the pair offsets' crease is noise, shown as zero; every baseline's shows
    scale = report["parts"]["pair"]["crease_scale"]
    assert scale == {"floor_deg": pytest.approx(1e-4), "hi_deg": 1.0, "beyond": 0}
    assert methods["pair"]["max_crease_deg"] < scale["floor_deg"]
    assert all(methods[name]["max_crease_deg"] > 10 * scale["floor_deg"]
               for name in ("independent", "farouki", "hoschek"))


def test_elber_errors_are_within_their_certificates_and_not_zero(report):
    """Per offset surface, everywhere certified (the bottle's pole too): the painted distance
    from S + d N (oi_offset_error, the measure of the tolerance) is within certified_bound,
    which is within the tolerance; the radial error | |A - S| - d | within
    certified_radial_bound; an approximation is never exact everywhere (issue 10: the demo
    used to paint 0.024 at tolerance 0.01)."""
    elber = report["parts"]["elber"]
    surfaces = elber["surfaces"]
    assert list(surfaces) == ["Body.offset", "Shoulder.offset"]
    for name, figures in surfaces.items():
        bound = figures["certified_bound"]
        assert figures["sampled_spans"] == 0, name
        assert 0.0 < figures["painted_max_offset_error"] <= bound * (1 + 1e-9), name
        assert bound <= elber["tolerance"], name
        assert 0.0 < figures["radial_max_error"] <= figures["certified_radial_bound"] * (
            1 + 1e-9), name
        assert figures["radial_max_error"] <= figures["painted_max_offset_error"], name
    assert elber["painted_max_offset_error"] <= elber["tolerance"]
    assert not elber["flags"]
    assert elber["certified_bound"] == max(f["certified_bound"] for f in surfaces.values())
    assert elber["radial_max_error"] == max(f["radial_max_error"] for f in surfaces.values())


def test_exact_offsets_are_exact_for_the_spline_whose_error_is_the_papers(report):
    """Bastl Example 3: the C1 quadratic spline is off the surface by about 2.1 % of the
    bounding-box diameter (the paper's figure; 2.15 % measured by
    core.methods.bastl.quadratic_spline), its
    exact offsets are off their triangles' exact offsets by rounding only."""
    exact = report["parts"]["exact"]
    diameter = exact["bounding_box_diameter"]
    assert diameter == pytest.approx(np.sqrt(19), rel=1e-4)  # the graph's box: 3 x 3 x 1
    assert exact["approximation_relative_error"] == pytest.approx(
        exact["approximation_max_error"] / diameter, rel=1e-12)
    assert 0.019 <= exact["approximation_relative_error"] <= 0.023
    assert 0.0 <= exact["pieces_own_offset_error"] < 1e-6 * diameter
    # the offsets' error from the original surface's exact offset (both ways, sampled) is of
    # the spline's order, and at least what the picture paints (result -> offset alone)
    assert 0.5 * exact["approximation_max_error"] <= exact["pieces_max_error"] <= (
        2 * exact["approximation_max_error"])
    assert exact["painted_max_error"] <= exact["pieces_max_error"] * (1 + 1e-6)
    assert exact["pieces"] >= exact["triangles"] == 4 * np.prod(exact["grid"])
    assert exact["degrees"] == [10] and all(type(d) is int for d in exact["degrees"])


def test_a_failing_part_is_reported_and_the_tour_goes_on(bpy, tmp_path, capsys):
    """In this process: a part raising an error with a two-line message, then the torus part;
    the failure is in the summary and report.json and on stderr in one line, the torus picture
    is still made."""
    from offset_inspector.batch import demo

    def broken(bpy, out):
        raise RuntimeError("the first line\nthe second line")

    tour = (demo.Part("broken", broken), demo.Part("torus_cusps", demo.torus_part))
    summary = demo.run(tmp_path, tour=tour)
    reason = "RuntimeError: the first line the second line"
    assert summary["failed"] == {"broken": reason}
    written = json.loads(pathlib.Path(summary["report"]).read_text())
    assert written["failed"] == {"broken": reason}
    assert written["parts"]["broken"]["failed"] == reason
    lines = [line for line in capsys.readouterr().err.splitlines() if "broken" in line]
    assert lines == [f"demo: broken: failed: {reason}"]
    assert pathlib.Path(summary["parts"]["torus_cusps"]) == (tmp_path / "tour" / "torus_cusps.png")
    assert (tmp_path / "tour" / "torus_cusps.png").stat().st_size > 10_000


def test_the_demo_command_exits_1_when_a_part_failed(bpy, tmp_path, capsys, monkeypatch):
    """The rest of the tour is written, the command says which part failed and exits 1 (not 2:
    the input was fine)."""
    import functools
    from offset_inspector.batch import cli, demo

    def broken(bpy, out):
        raise RuntimeError("no luck")

    tour = (demo.Part("broken", broken), demo.Part("torus_cusps", demo.torus_part))
    monkeypatch.setattr(demo, "run", functools.partial(demo.run, tour=tour))
    assert cli.main(["demo", "--out", str(tmp_path / "tour")]) == 1
    err = capsys.readouterr().err
    assert "offset_inspector: demo: 1 part(s) failed: broken" in err.splitlines()
    assert (tmp_path / "tour" / "tour" / "torus_cusps.png").exists()


# ---------------------------------------------------------------- the same demo on every Blender

def pictures(folder):
    return sorted(path.relative_to(folder) for path in folder.rglob("*.png"))


def figures(report, path=""):
    """{path: number} of every number in report.json but timings (keys ending in 'seconds')."""
    if isinstance(report, dict):
        return {k: v for key, value in report.items() if not key.endswith("seconds")
                for k, v in figures(value, f"{path}/{key}").items()}
    if isinstance(report, list):
        return {k: v for i, value in enumerate(report)
                for k, v in figures(value, f"{path}[{i}]").items()}
    if isinstance(report, (int, float)) and not isinstance(report, bool):
        return {path: float(report)}
    return {}


def test_same_demo_on_every_tested_blender(demo_run):
    """`make test` runs the versions one after the other (OI_BLENDERS, oldest first), keeping each
    demo in OI_DEMO_OUTPUTS: each version compares its demo with those of the versions run
    before it: the same pictures (mean colour difference under 1/255 in every one) and the same
    report.json figures to 1e-9 (relative to the figure, at least 1). Run alone (no
    OI_BLENDERS), the demo is compared with itself read back."""
    import bpy
    out, _ = demo_run
    own = version_name(bpy.app.version)
    order = os.environ.get("OI_BLENDERS", own).split()
    keep = pathlib.Path(os.environ.get("OI_DEMO_OUTPUTS", out.parent))
    earlier = [keep / v for v in order[:order.index(own)]] if own in order else []
    for folder in earlier:
        assert folder.is_dir(), f"no demo of bpy {folder.name} kept in {keep}"
    report = figures(json.loads((out / "report.json").read_text()))
    assert len(report) > 50 and len(pictures(out)) == 5
    for folder in earlier or [out]:
        assert pictures(folder) == pictures(out)
        for name in pictures(out):
            theirs, ours = png_pixels(folder / name), png_pixels(out / name)
            assert theirs.shape == ours.shape, name
            difference = np.abs(theirs[..., :3] - ours[..., :3]).mean()
            assert difference < 1 / 255, (folder.name, str(name), difference * 255)
        other = figures(json.loads((folder / "report.json").read_text()))
        assert other.keys() == report.keys(), folder.name
        for key, value in report.items():
            assert abs(other[key] - value) <= 1e-9 * max(1.0, abs(value)), (folder.name, key,
                                                                           other[key], value)
