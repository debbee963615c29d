"""The batch inspection as users run it: `python <repo> diagnose|render ...` in a subprocess.

diagnose writes PLY inspection meshes with the oi_* attributes and report.json with the figures
(the G1 bottle: the pair method closes the gap the others open); render writes PNGs with the
legend in the picture and index.html, which headless Chromium loads with every picture shown.
"""
import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from ..conftest import TEAPOT
from ..support import assert_refused, bpt_text, png_pixels, run_command

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]


def run(*args, cwd=None):
    return run_command(*args, cwd=cwd)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.models import models, primitives
    folder = tmp_path_factory.mktemp("inputs")
    exchange.write(folder / "bottle.json", models.bottle())
    exchange.write(folder / "torus.json", [primitives.torus(2.0, 0.5)])
    exchange.write(folder / "circle.json", [primitives.circle()])
    (folder / "broken.json").write_text('{"format": "offset-inspector", "version": 1, "ent')
    return folder


@pytest.fixture(scope="module")
def lid(tmp_path_factory):
    """The teapot's lid (its last four patches: two rings of two) as a .bpt file."""
    from offset_inspector.core.formats import bpt
    path = tmp_path_factory.mktemp("lid") / "lid.bpt"
    path.write_text(bpt_text(bpt.read(TEAPOT)[28:32]))
    return path


def ply_vertex_data(path):
    import trimesh
    mesh = trimesh.load(path, file_type="ply", process=False)
    raw = mesh.metadata["_ply_raw"]
    return mesh, raw["vertex"]["data"], raw["face"]["data"]


def test_diagnose_writes_meshes_and_the_report(inputs, tmp_path):
    result = run("diagnose", inputs / "bottle.json", "--distance", "3", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["distance"] == 3.0 and report["methods"]["pair"] == "ran"
    # the G1 network: body and shoulder joined G1, each closing smoothly round the axis, the
    # body's pole at the bottom, one grid component of the two
    network = report["network"]
    assert network["boundaries"] == network["g1"] == network["c1_after_reparameterisation"] == 1
    assert network["crease"] == 0 and network["extraordinary_corners"] == 0
    assert network["pole_corners"] == 1 and network["smooth_closures"] == 2
    assert [c["surfaces"] for c in network["components"]] == [["Body", "Shoulder"]]
    objects = {(o["method"], o["name"]): o for o in report["objects"]}
    for name in ("Body", "Shoulder"):
        base = objects[(None, name)]
        assert base["role"] == "base" and base["gap"] <= 1e-9 and base["crease_deg"] <= 1e-4
        assert base["cusp_area"] == 0.0 and base["surface_area"] > 0
        pair = objects[("pair", f"{name}.offset")]
        # Satoh et al.: the pair's offsets join with no gap and no crease
        assert pair["source"] == [name] and pair["gap"] <= 1e-9 and pair["crease_deg"] <= 1e-4
        assert 0 < pair["max_offset_error"] < 0.5 and pair["timings"]["offset"] > 0
        # the method's own error, sampled both ways, and the painted one (result -> offset at
        # the mesh's vertices) agree: the mesh finds no farther point than the dense measure
        method = pair["method_figures"]
        assert method["error_measure"] == "sampled"
        assert method["max_error"] == max(method["max_error_to_offset"],
                                          method["max_error_from_offset"])
        assert pair["max_offset_error"] <= 1.01 * method["max_error_to_offset"]
        elber = objects[("elber", f"{name}.offset")]
        assert elber["bound"] > 0 and elber["max_offset_error"] > 0
        # one measure: the painted distance from S + d N is within the certified bound, which
        # is within the tolerance (the bottle's pole certified too)
        assert elber["bound_measure"] == "certified"
        assert elber["max_offset_error"] <= elber["bound"] * (1 + 1e-9)
        assert elber["method_figures"]["certified_radial_bound"] <= elber["bound"]
    assert base["degenerate_points"] == 0 and objects[(None, "Body")]["degenerate_points"] > 0
    # issue 10: every method that takes a tolerance paints an offset error within it (the
    # default, 1e-3 of the model's diagonal), unless it says it missed
    for figures in report["objects"]:
        if figures["role"] == "offset":
            missed = any("tolerance not reached" in f
                         for f in figures["method_figures"].get("flags", []))
            assert figures["tolerance"] > 0 and not missed, figures["method_figures"]
            assert 0 < figures["max_offset_error"] <= figures["tolerance"], figures["name"]
    for figures in report["objects"]:
        mesh, vertex, face = ply_vertex_data(tmp_path / figures["mesh"])
        assert len(mesh.vertices) == figures["vertices"]
        names = set(vertex.dtype.names)
        assert {"oi_gap", "oi_crease_deg", "oi_degenerate"} <= names
        assert "oi_patch" in face.dtype.names
        # every record's figures are its own mesh's (the offsets' oi_cusp: the base's d kappa)
        assert np.isclose(vertex["oi_cusp"].max(), figures["max_cusp"])
        if figures["role"] == "base":
            assert {"oi_gauss", "oi_mean", "oi_kmin", "oi_kmax", "oi_zebra",
                    "oi_draft_deg"} <= names
        else:
            assert np.isclose(vertex["oi_offset_error"].max(), figures["max_offset_error"])
            # the loops counted are the PLY's oi_loop vertices (none: no area, no loop)
            looped = int(vertex["oi_loop"].astype(bool).sum())
            assert (looped == 0) == (figures["loops"]["count"] == 0) \
                == (figures["loops"]["area"] == 0.0)
        assert vertex["oi_gap"].max() == pytest.approx(figures["gap"])
        for name in names - {"x", "y", "z", "nx", "ny", "nz"}:
            assert np.all(np.isfinite(vertex[name].astype(float))), name


def inspected(folder, name, surfaces, distance):
    """{(method, name): figures} of inspect.inspect_file on the surfaces written as JSON."""
    from offset_inspector.batch import inspect
    from offset_inspector.core.formats import exchange
    path = folder / f"{name}.json"
    exchange.write(path, surfaces)
    found = inspect.inspect_file(path, distance)
    assert not found.refused and set(found.skipped) == {"pair"}  # one surface: no G1 pair
    return {(r["method"], r["name"]): r["figures"] for r in found.records}


@pytest.mark.parametrize("ratio", [0.6, 1.2])
def test_report_cusp_figures_of_torus_offsets_are_their_own(tmp_path, ratio):
    # the torus (R 2, r 0.5) offset by d = -ratio * r into its tube is the torus of tube radius
    # |r + d|: d * kappa = ratio everywhere, so the offset folds all over (ratio > 1) or nowhere,
    # and the cusp area is measured on each record's own mesh
    from offset_inspector.core.models import primitives
    major, minor = 2.0, 0.5
    d = -ratio * minor
    figures = inspected(tmp_path, "torus", [primitives.torus(major, minor)], d)
    assert set(figures) == {(None, "torus"), ("elber", "torus.offset"),
                            ("independent", "torus.offset")}
    for (method, _), f in figures.items():
        radius = minor if method is None else abs(minor + d)
        assert f["surface_area"] == pytest.approx(4 * np.pi ** 2 * major * radius, rel=0.01)
        assert f["max_cusp"] == pytest.approx(ratio, rel=1e-9)
        assert f["cusp_area"] == (f["surface_area"] if ratio > 1 else 0.0)
        if method is not None:  # issue 13: past the tube radius all of it is a loop (the
            # offset tube lies 2 r - |d| < |d| from the torus), before it none
            assert f["loops"]["count"] == (1 if ratio > 1 else 0)
            assert f["loops"]["area"] == pytest.approx(f["surface_area"] if ratio > 1 else 0.0,
                                                       rel=1e-12)


def test_report_areas_of_flat_and_spherical_offsets(tmp_path):
    from offset_inspector.core.models import primitives
    from offset_inspector.core.splines.bspline import BSplineSurface
    corners = np.array([[[0, 0, 0], [0, 3, 0.5]], [[2, 0, 0], [2, 3, 0.5]]], float)
    sheet = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), corners, name="sheet")
    flat = inspected(tmp_path, "sheet", [sheet], 0.4)
    base_area = flat[(None, "sheet")]["surface_area"]
    assert base_area == pytest.approx(2 * np.hypot(3, 0.5), rel=1e-12)
    for method in ("elber", "independent"):
        offset = flat[(method, "sheet.offset")]
        assert offset["surface_area"] == pytest.approx(base_area, rel=1e-12)  # a flat offset
        assert offset["cusp_area"] == 0.0 and offset["max_cusp"] == 0.0
    # a sphere of radius r offset outwards by d: the area grows by (r + d)^2 / r^2
    r, d = 2.0, 0.5
    ball = inspected(tmp_path, "ball", [primitives.sphere(r, name="ball")], d)
    base_area = ball[(None, "ball")]["surface_area"]
    assert base_area == pytest.approx(4 * np.pi * r ** 2, rel=0.01)
    for method in ("elber", "independent"):
        offset = ball[(method, "ball.offset")]
        assert offset["surface_area"] / base_area == pytest.approx((r + d) ** 2 / r ** 2,
                                                                   rel=5e-3)
        assert offset["cusp_area"] == 0.0
        assert offset["max_cusp"] == pytest.approx(-d / r, rel=1e-5)  # d * (-1 / r)


def level_line_directions(surface, u, v, view, axis):
    """(unit level-line direction of the stripe phase phi, unit normal) at (u, v): the surface
    gradient of phi (solved with the first fundamental form) turned by 90 degrees about N."""
    from offset_inspector.core.inspection import diagnostics
    ders = surface.derivatives(u, v, 2)
    _, phi_u, phi_v = diagnostics.reflection_angle_derivatives(ders, view, axis)
    normals, *_ = diagnostics.normal_derivatives(ders)
    su, sv = ders[1, 0], ders[0, 1]
    e, f, g = (np.einsum("ij,ij->i", x, y) for x, y in ((su, su), (su, sv), (sv, sv)))
    det = e * g - f * f
    gradient = (((g * phi_u - f * phi_v) / det)[:, None] * su
                + ((e * phi_v - f * phi_u) / det)[:, None] * sv)
    line = np.cross(normals, gradient)
    return line / np.linalg.norm(line, axis=1)[:, None], normals


def bottle_join_stripes(view, axis):
    """(crossings, kinks in degrees) of the zebra stripes along the visible part of the bottle's
    rim on the batch's inspection mesh: the stripe boundaries (oi_zebra = 1/2) met walking
    round the rim, and the angle between the stripes' directions on the two sides."""
    from offset_inspector.batch import inspect
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.models import models
    body, shoulder = models.bottle()
    inspection = diagnostics.inspection_mesh([body, shoulder], inspect.RESOLUTION_PER_SPAN)
    values = diagnostics.inspect("ZEBRA", inspection, view=view, axis=axis)["oi_zebra"]
    uv, owner = inspection.mesh.uv, inspection.owner
    rim = np.flatnonzero((owner == 0) & (uv[:, 0] == 1.0))
    rim = rim[np.argsort(uv[rim, 1])]
    v = uv[rim, 1]
    on_body, normals = level_line_directions(body, np.ones_like(v), v, view, axis)
    on_shoulder, _ = level_line_directions(shoulder, np.zeros_like(v), v, view, axis)
    visible = normals @ (np.asarray(view) / np.linalg.norm(view)) < -0.2
    side = np.sign(values[rim] - 0.5)[visible]
    crossings = int(np.sum(side[1:] != side[:-1]))
    kinks = np.degrees(np.arccos(np.clip(np.abs(np.sum(on_body * on_shoulder, axis=1)), 0, 1)))
    return crossings, kinks[visible]


def test_batch_zebra_stripes_cross_the_bottle_join_and_kink_there():
    from offset_inspector.batch import inspect
    view, axis = np.array(inspect.ZEBRA_VIEW), np.array(inspect.ZEBRA_AXIS)
    # the light lines lie in the picture plane, 60 degrees from its vertical (+z projected)
    unit = view / np.linalg.norm(view)
    up = np.array([0.0, 0.0, 1.0]) - unit[2] * unit
    assert abs(axis @ view) < 1e-12 and np.linalg.norm(axis) == pytest.approx(1.0, abs=1e-12)
    assert axis @ up / np.linalg.norm(up) == pytest.approx(0.5, abs=1e-12)
    crossings, kinks = bottle_join_stripes(view, axis)
    assert crossings >= 16     # measured: 24 stripe boundaries cross the visible rim
    assert np.median(kinks) > 8.0 and np.percentile(kinks, 75) > 12.0  # measured 11, 16
    # against vertical light lines (the former default axis): the stripes cross the rim as
    # often (20) but hardly bend there (median 1.7 degrees): the G1 join does not show
    vertical_crossings, vertical_kinks = bottle_join_stripes(view, (0.0, 0.0, 1.0))
    assert vertical_crossings >= 16 and np.median(vertical_kinks) < 3.0


def chromium_dom(page, tmp_path):
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("chromium is not installed (make test installs it)")
    result = subprocess.run([chromium, *CHROMIUM_FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                             "--virtual-time-budget=5000", "--dump-dom", page.as_uri()],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_render_writes_pictures_with_a_legend_and_an_index(inputs, tmp_path, addon):
    from offset_inspector.bridge import legend
    # the torus with tube radius 0.5 offset by -0.6 into its tube: d * kappa = 1.2 everywhere
    result = run("render", inputs / "torus.json", "--distance", "-0.6", "--diagnostic", "cusp",
                 "--out", tmp_path, "--views")
    assert result.returncode == 0, result.stderr[-3000:]
    pictures = sorted(tmp_path.glob("*.png"))
    assert [p.name for p in pictures] == [f"cusp.input_surfaces.{view}.png"
                                          for view in ("back", "below", "front", "top")]
    for picture in pictures:
        pixels = png_pixels(picture)
        assert pixels.shape == (540, 960, 4)
        assert pixels[..., :3].std() > 0.05  # not blank
        # the legend (bridge.legend): a dark panel at the bottom centre holding the colour bar
        # of the cusp scale on [0, 2]: blue at its left end, red at its right end, grey between
        bar_row = pixels[int((0.5 - 0.25 * sum(legend.BAR_Y)) * 540)]
        ends = (0.5 + 0.5 * legend.BAR_X[0] + 0.005, 0.5, 0.5 + 0.5 * legend.BAR_X[1] - 0.005)
        left, middle, right = (bar_row[int(f * 960), :3] for f in ends)
        assert left[2] > left[0] + 0.2 and right[0] > right[2] + 0.2
        assert abs(middle[0] - middle[2]) < 0.1
        panel = pixels[int((0.5 - 0.5 * (legend.PANEL_BOTTOM + 0.02)) * 540),
                       int(0.3 * 960):int(0.7 * 960), :3]
        assert np.median(panel) < 0.35  # dark (lit by the studio light), with the min/max text
        # the torus itself is painted: d * kappa = 1.2 is light red in that map
        model = pixels[:int(0.7 * 540)]
        reddish = (model[..., 0] > model[..., 2] + 0.03) & (model[..., 0] > 0.4)
        assert reddish.mean() > 0.05
    report = json.loads((tmp_path / "report.json").read_text())
    torus = next(o for o in report["objects"] if o["name"] == "torus")
    assert torus["max_cusp"] == pytest.approx(1.2) and torus["cusp_area"] == torus["surface_area"]
    index = tmp_path / "index.html"
    text = index.read_text()
    assert all(p.name in text for p in pictures) and "oi_cusp" in text
    assert "cusp d * kappa (the offset folds at &gt;= 1); 0 to 2" in text  # the scale stated
    # where the worst value is (d * kappa is 1.2 everywhere: one vertex of them, on the torus),
    # and the views of the four that show it, in every caption
    number = r"-?[0-9.e+-]+"
    worst = re.findall(rf"<br>worst oi_cusp 1\.2 on torus \(torus at \(u, v\) = \({number}, "
                       rf"{number}\), position \({number}, {number}, {number}\)\): seen in the "
                       r"([a-z, ]+) views?</figcaption>", text)
    assert len(worst) == 4 and len(set(worst)) == 1, worst
    dom = chromium_dom(index, tmp_path)
    assert 'data-images="4/4"' in dom, dom[-2000:]
    assert dom.count('data-loaded="960"') == 4


def test_pictures_of_one_diagnostic_share_one_scale(inputs, tmp_path):
    """render --diagnostic crease of the G1 bottle: the inputs, the pair offsets and the
    independent ones on one crease scale, log from 1e-4 to the pair method's 1 degree (the
    inputs' and the pair's noise at the bottom, the independent offsets' 0.4 degrees on it),
    stated in every caption of index.html."""
    result = run("render", inputs / "bottle.json", "--distance", "1.5", "--diagnostic",
                 "crease", "--methods", "pair,independent", "--out", tmp_path)
    assert result.returncode == 0, result.stderr[-3000:]
    text = (tmp_path / "index.html").read_text()
    captions = re.findall(r"colour scale:\n(.*?)(?:<br>|</figcaption>)", text, re.S)
    assert len(captions) == 3 and len(set(captions)) == 1, captions
    assert captions[0].startswith("crease along the joins (normal angle, degrees), log scale "
                                  "from 0.0001; &lt;= 0.0001 to 1; &gt; 1: beyond the angle "
                                  "tolerance (0)")
    report = json.loads((tmp_path / "report.json").read_text())
    noise = [o["crease_deg"] for o in report["objects"] if o["method"] in (None, "pair")]
    assert len(noise) == 4 and max(noise) < 1e-4  # below the floor: the scale's zero colour
    shown = [o["crease_deg"] for o in report["objects"] if o["method"] == "independent"]
    assert 0.01 < max(shown) < 1.0


@pytest.mark.parametrize("case", ["missing", "broken", "no surface", "distance 0",
                                  "unknown diagnostic"])
def test_bad_input_exits_2_with_one_line(inputs, tmp_path, case):
    out = tmp_path / "out"
    args = {
        "missing": (["diagnose", inputs / "none.json", "--distance", "1", "--out", out],
                    ["none.json: no such file"]),
        "broken": (["diagnose", inputs / "broken.json", "--distance", "1", "--out", out],
                   ["broken.json"]),
        "no surface": (["diagnose", inputs / "circle.json", "--distance", "1", "--out", out],
                       ["circle.json: holds no NURBS surface"]),
        "distance 0": (["diagnose", inputs / "torus.json", "--distance", "0", "--out", out],
                       ["distance must be a non-zero"]),
        "unknown diagnostic": (["render", inputs / "torus.json", "--distance", "1",
                                "--diagnostic", "shine", "--out", out],
                               ["unknown diagnostic 'shine'"]),
    }[case]
    assert_refused(run(*args[0]), *args[1])
    assert not out.exists()


def test_a_bound_partly_sampled_says_so():
    """Where some spans of an elber result have no certificate, the report's bound is the
    larger of the certified and the sampled figure and says it is partly sampled."""
    from offset_inspector.batch import inspect
    assert inspect.bound_figures({"certified_bound": 0.004}) == {
        "bound": 0.004, "bound_measure": "certified"}
    assert inspect.bound_figures({"certified_bound": 0.004, "sampled_spans": 3,
                                  "sampled_bound": 0.006}) == {
        "bound": 0.006, "bound_measure": "certified + sampled"}
    assert inspect.bound_figures({"sampled_spans": 9, "sampled_bound": 0.002}) == {
        "bound": 0.002, "bound_measure": "certified + sampled"}


def trimmed_away_patch():
    """A quadratic triangular patch (the paraboloid z = x^2 + y^2 over the unit triangle) whose
    trim u <= -0.1 keeps none of it: its inspection mesh has no vertex inside the trim."""
    from offset_inspector.core.splines.triangular import (TriangularBezier, TrimPolynomial,
                                                          canonical_indices)
    heights = {(2, 0, 0): 1.0, (0, 2, 0): 1.0}
    points = [[i / 2, j / 2, heights.get((i, j, k), 0.0)] for i, j, k in canonical_indices(2)]
    return TriangularBezier.canonical(2, np.array(points), name="trimmed_away",
                                      trim=[TrimPolynomial.canonical(1, [-1.1, -0.1, -0.1])])


def test_an_object_with_no_vertex_inside_its_trims_reports_null_figures(tmp_path):
    """Issue 15: diagnose and render with exact ended in a traceback ("zero-size array to
    reduction operation maximum") on a piece with no vertex inside its trim. Its maxima are
    null now, with counted_vertices 0; the offset (the exact method ignores the input's trim:
    the whole paraboloid's exact offset) is measured as usual."""
    from offset_inspector.core.formats import exchange
    source = tmp_path / "trimmed.json"
    exchange.write(source, [trimmed_away_patch()])
    out = tmp_path / "report"
    result = run("diagnose", source, "--distance", "0.2", "--methods", "exact,elber",
                 "--out", out)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr[-2000:]
    report = json.loads((out / "report.json").read_text())
    assert report["methods"]["exact"] == "ran" and report["methods"]["elber"].startswith(
        "refused")
    assert report["counts"] == {"exact": {"offsets": 1, "offset_pieces": 1,
                                          "approximation_triangles": 0}}
    base, offset = report["objects"]
    assert (base["name"], base["vertices"], base["counted_vertices"]) == ("trimmed_away", 0, 0)
    assert base["gap"] is base["crease_deg"] is base["max_cusp"] is None
    assert base["surface_area"] == base["cusp_area"] == 0.0
    assert (tmp_path / "report" / base["mesh"]).stat().st_size > 0  # an empty PLY
    assert offset["name"] == "trimmed_away.offset" and offset["counted_vertices"] > 0
    assert offset["max_offset_error"] < 1e-9 and offset["offset_pieces"] == 1

    pictures = tmp_path / "pictures"
    result = run("render", source, "--distance", "0.2", "--methods", "exact,elber",
                 "--diagnostic", "cusp", "--out", pictures)  # only the base: nothing to draw
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr[-2000:]
    assert not list(pictures.glob("*.png"))
    assert json.loads((pictures / "report.json").read_text())["objects"][0]["max_cusp"] is None


def test_exact_pieces_of_a_surface_are_one_record_with_its_counts(tmp_path):
    """The exact method's pieces of one surface are one object (one record, one PLY with
    oi_patch telling the pieces apart); the quadratic spline's triangles are counted apart,
    not as offsets. Bastl's Example 3 on the 1 x 1 grid given by --grid: 4 triangles."""
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.methods.bastl import quadratic_spline
    source = tmp_path / "example3.json"
    exchange.write(source, [quadratic_spline.example3_surface()])
    out = tmp_path / "report"
    result = run("diagnose", source, "--distance", "0.1", "--methods", "exact", "--grid", "1x1",
                 "--out", out)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((out / "report.json").read_text())
    offsets = [o for o in report["objects"] if o["role"] == "offset"]
    (offset,) = offsets
    pieces = offset["offset_pieces"]
    assert report["counts"] == {"exact": {"offsets": 1, "offset_pieces": pieces,
                                          "approximation_triangles": 4}}
    assert (offset["name"], offset["approximation_triangles"], offset["grid"]) == (
        "example3.offset", 4, "1x1")
    assert pieces >= 4 and offset["source"] == ["example3"]
    assert offset["method_figures"]["error_measure"] == "sampled"
    _, _, face = ply_vertex_data(out / offset["mesh"])
    assert set(np.unique(face["oi_patch"])) == set(range(pieces))


def test_a_real_exact_offset_with_an_empty_piece_is_inspected(bpy, addon, tmp_path):
    """The case of issue 15 made small: triangle 2 of the 3 x 4 quadratic spline of Blender's
    NURBS sphere (radius 2) offset by 0.5 had a piece with no vertex on the batch's mesh
    (SurfSphere.quadratic.2.offset.5) and diagnose ended in a traceback. Its pieces are one
    record now; whatever they are, the command succeeds."""
    exchange = addon.core.formats.exchange
    quadratic_spline = addon.core.methods.bastl.quadratic_spline
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=2.0)
    (sphere,) = addon.bridge.nurbs_read.exact_entities(bpy.context.object)
    # the free fit's triangle (poles not collapsed), as the exact method had it then
    triangle = quadratic_spline.approximate(sphere, grid=(3, 4), collapse_poles=False)[2]
    triangle.meta = {}
    source = tmp_path / "triangle.json"
    exchange.write(source, [triangle])
    out = tmp_path / "report"
    result = run("diagnose", source, "--distance", "0.5", "--methods", "exact", "--out", out)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr[-2000:]
    report = json.loads((out / "report.json").read_text())
    assert [o["name"] for o in report["objects"]] == [triangle.name, f"{triangle.name}.offset"]
    assert report["counts"]["exact"]["offsets"] == 1


@pytest.mark.parametrize("tolerance", [None, 2e-3])
def test_diagnose_of_a_bpt_file_records_its_tolerance_and_every_default(lid, tmp_path,
                                                                          tolerance):
    """Issue 16: diagnose had no --tolerance and did not say which it used. The one given, or
    1e-3 of the whole file's diagonal, is every (non-exact) method's and is in report.json
    with every default used."""
    from offset_inspector.core.formats import bpt
    from offset_inspector.core.splines.bspline import bounding_box_diagonal
    given = [] if tolerance is None else ["--tolerance", str(tolerance)]
    result = run("diagnose", lid, "--distance", "0.05", "--methods", "ELBER,Independent",
                 *given, "--out", tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((tmp_path / "report.json").read_text())
    expected = tolerance or 1e-3 * bounding_box_diagonal(*bpt.read(lid))
    assert report["settings"]["tolerance"] == pytest.approx(expected, rel=1e-12)
    assert report["settings"]["methods"] == ["elber", "independent"]
    assert ("tolerance" in report["defaults"]) == (tolerance is None)
    assert "methods" not in report["defaults"]  # given
    offsets = [o for o in report["objects"] if o["role"] == "offset"]
    assert len(offsets) == 8 and {o["name"] for o in offsets} == {
        f"lid.{n:02d}.offset" for n in range(4)}
    for record in offsets:
        assert record["tolerance"] == pytest.approx(expected, rel=1e-12)
        assert record["max_offset_error"] <= record["tolerance"]


def test_diagnose_runs_pair_on_every_g1_pair_of_the_file(lid, tmp_path):
    """Issue 16: pair was refused for every real file (it needs two surfaces). The lid's four
    patches join G1 in a ring of four: pair runs on each pair, and each pair's offsets join
    with no gap and no crease (Satoh et al.), named after the partner."""
    from offset_inspector.core.formats import bpt
    from offset_inspector.core.geometry import boundary
    patches = bpt.read(lid)
    joins, _ = boundary.g1_joins(patches, 1.0)
    expected = [[patches[i].name, patches[j].name] for i, j, _ in joins]
    assert len(expected) == 4
    result = run("diagnose", lid, "--distance", "0.05", "--methods", "pair", "--out", tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    assert not [line for line in result.stderr.splitlines() if ": progress: " not in line]
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["methods"] == {"pair": "ran"}
    assert report["pairs"] == [{"surfaces": pair, "status": "ran"} for pair in expected]
    assert report["counts"]["pair"]["offsets"] == 2 * len(expected)
    offsets = {o["name"]: o for o in report["objects"] if o["role"] == "offset"}
    for a, b in expected:
        for name, partner in ((a, b), (b, a)):
            record = offsets[f"{name}.offset (with {partner})"]
            assert record["source"] == [name]
            assert record["gap"] <= 1e-9 and record["crease_deg"] <= 1e-4
            assert record["max_offset_error"] <= record["tolerance"]


def test_pair_is_skipped_with_one_line_when_no_two_surfaces_join_g1(tmp_path):
    from offset_inspector.core.formats import exchange
    from ..core.geometry.test_boundary import kinked_pair
    source = tmp_path / "creased.json"
    exchange.write(source, list(kinked_pair(121.0)))
    out = tmp_path / "out"
    result = run("diagnose", source, "--distance", "0.1", "--out", out)
    assert result.returncode == 0, result.stderr[-2000:]
    (line,) = [line for line in result.stderr.splitlines() if ": progress: " not in line]
    assert line == ("offset_inspector: pair: skipped: no two surfaces share a G1 boundary (unit "
                    "normals within 1 degree along a common edge; 1 common boundary found, "
                    "none G1)")
    report = json.loads((out / "report.json").read_text())
    assert report["methods"]["pair"] == line.split("pair: ", 1)[1]
    assert report["methods"]["elber"] == report["methods"]["independent"] == "ran"
    assert report["pairs"] == [] and "pair" not in report["counts"]


def test_render_pictures_several_diagnostics_from_one_inspection(lid, tmp_path, addon):
    """Issue 16: one diagnostic per run, everything recomputed each time. --diagnostic a,b,c
    (any case) pictures them all from one inspection, the same pictures separate runs make,
    with one index.html and report.json (its settings: the defaults used)."""
    import time
    common = ["--distance", "0.05", "--methods", "elber"]
    start = time.perf_counter()
    result = run("render", lid, *common, "--diagnostic", "CUSP,gap,Offset_Error,cusp",
                 "--out", tmp_path / "all")
    together = time.perf_counter() - start
    assert result.returncode == 0, result.stderr[-3000:]
    names = sorted(p.name for p in (tmp_path / "all").glob("*.png"))
    assert names == ["cusp.input_surfaces.front.png", "gap.elber_offsets.front.png",
                     "gap.input_surfaces.front.png", "offset_error.elber_offsets.front.png"]
    text = (tmp_path / "all" / "index.html").read_text()
    assert all(name in text for name in names)
    report = json.loads((tmp_path / "all" / "report.json").read_text())
    assert report["settings"]["engine"] == "workbench" and report["settings"]["views"] == [
        "front"]
    assert {"engine", "views", "tolerance"} <= set(report["defaults"])
    start = time.perf_counter()
    for diagnostic in ("cusp", "gap", "offset_error"):
        result = run("render", lid, *common, "--diagnostic", diagnostic,
                     "--out", tmp_path / diagnostic)
        assert result.returncode == 0, result.stderr[-3000:]
    apart = time.perf_counter() - start
    for name in names:
        alone = png_pixels(tmp_path / name.split(".")[0] / name)
        assert np.abs(png_pixels(tmp_path / "all" / name) - alone).max() <= 2 / 255, name
    print(f"render of 3 diagnostics: {together:.1f} s in one run, {apart:.1f} s in three")
    assert together < apart


def test_render_refuses_an_unknown_diagnostic_in_a_list_before_any_work(lid, tmp_path):
    out = tmp_path / "out"
    assert_refused(run("render", lid, "--distance", "0.05", "--diagnostic", "cusp,shine",
                       "--out", out), "unknown diagnostic 'shine'", "offset_error")
    assert_refused(run("render", lid, "--distance", "0.05", "--diagnostic", ",",
                       "--out", out), "give one or more diagnostics")
    assert not out.exists()
