"""The batch command as users run it: `python <repo> SUB ...` in a subprocess.

bpy stays out of this process: the .blend for `convert` is made by a bpy subprocess too.
"""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from offset_inspector.core.formats import exchange

from ..conftest import ROOT
from ..support import assert_refused, flat_patch, run_command

HAS_BPY = subprocess.run([sys.executable, "-c", "import importlib.util as u; "
                          "exit(u.find_spec('bpy') is None)"]).returncode == 0
needs_bpy = pytest.mark.skipif(not HAS_BPY, reason="the bpy module is not installed")


def run(*args, cwd=None, home=None):
    env = dict(os.environ, HOME=str(home)) if home else None
    return run_command(*args, cwd=cwd, env=env, timeout=120)


def test_cli_imports_without_bpy():
    # a fresh interpreter: other test files may have imported bpy into this one
    check = textwrap.dedent(f"""
        import runpy, sys
        main = runpy.run_path({str(ROOT / "__main__.py")!r}, run_name="not_main")
        main["load_package"]()
        from offset_inspector.batch import cli
        assert "bpy" not in sys.modules
        sys.exit(cli.main(["offset", "a.json", "--method", "pair", "--distance", "1", "-o", "b"]))
    """)
    result = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True,
                            timeout=60)
    assert_refused(result, "a.json: no such file")


BAD_ARGUMENTS = {
    "nothing": ([], ["SUBCOMMAND"]),
    "unknown subcommand": (["thicken", "x"], ["invalid choice", "thicken"]),
    "unknown option": (["demo", "--out", "d", "--fast"], ["--fast"]),
    "convert without -o": (["convert", "in.blend"], ["convert", "-o"]),
    "offset bad method": (["offset", "in.json", "--method", "magic", "--distance", "1", "-o", "o"],
                          ["offset", "--method", "magic"]),
    "offset distance text": (["offset", "in.json", "--method", "elber", "--distance", "far",
                              "-o", "o"], ["--distance", "far"]),
    "offset distance nan": (["offset", "in.json", "--method", "elber", "--distance", "nan",
                             "-o", "o"], ["--distance", "nan"]),
    "offset tolerance zero": (["offset", "in.json", "--method", "exact", "--distance", "1",
                               "--tolerance", "0", "-o", "o"], ["--tolerance"]),
    "offset without distance": (["offset", "in.json", "--method", "elber", "-o", "o"],
                                ["one of the arguments --distance --distance-field is required"]),
    "offset distance and field": (["offset", "in.json", "--method", "elber", "--distance", "1",
                                   "--distance-field", "d.json", "-o", "o"],
                                  ["--distance-field: not allowed with argument --distance"]),
    "diagnose without distance": (["diagnose", "in.json", "--out", "d"], ["--distance"]),
    "render bad engine": (["render", "in.json", "--distance", "1", "--diagnostic", "cusp",
                           "--out", "d", "--engine", "eevee"], ["--engine", "eevee"]),
    "demo without out": (["demo"], ["--out"]),
    "diagnose unknown method": (["diagnose", "in.json", "--distance", "1", "--out", "d",
                                 "--methods", "elber,magic"], ["--methods", "elber,magic"]),
    "diagnose grid 0": (["diagnose", "in.json", "--distance", "1", "--out", "d", "--methods",
                         "exact", "--grid", "0x3"], ["--grid", "0x3"]),
    "render grid text": (["render", "in.json", "--distance", "1", "--diagnostic", "cusp",
                          "--out", "d", "--grid", "fine"], ["--grid", "fine"]),
}


@pytest.mark.parametrize("case", sorted(BAD_ARGUMENTS))
def test_bad_arguments_exit_2_with_one_line(case):
    args, pieces = BAD_ARGUMENTS[case]
    assert_refused(run(*args), *pieces)


def test_offset_refuses_a_zero_distance_and_a_missing_file(tmp_path):
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.models import primitives
    source = tmp_path / "torus.json"
    exchange.write(source, [primitives.torus()])
    out = tmp_path / "out.json"
    assert_refused(run("offset", source, "--method", "elber", "--distance", "0", "-o", out),
                   "distance must not be 0")
    assert_refused(run("offset", tmp_path / "none.json", "--method", "elber", "--distance", "1",
                       "-o", out), "none.json: no such file")
    assert not out.exists()


@pytest.mark.parametrize("args", [
    ["diagnose", "in.json", "--distance", "2", "--out", "d"],
    pytest.param(["render", "in.blend", "--distance", "2", "--diagnostic", "cusp", "--out", "d"],
                 marks=needs_bpy),
])
def test_inspection_subcommands_refuse_a_missing_input(args, tmp_path):
    assert_refused(run(*args, cwd=tmp_path), args[1], "no such file")


def test_help_exits_0():
    result = run("--help")
    assert result.returncode == 0 and "convert" in result.stdout and result.stderr == ""
    result = run("offset", "-h")
    assert result.returncode == 0 and "--method" in result.stdout


def test_convert_refuses_missing_and_foreign_files(tmp_path):
    assert_refused(run("convert", tmp_path / "none.blend", "-o", tmp_path / "o.json"),
                   "none.blend", "no such file")
    assert_refused(run("convert", tmp_path, "-o", tmp_path / "o.json"), "not a file")
    text = tmp_path / "notes.blend"
    text.write_text("not a blend file")
    assert_refused(run("convert", text, "-o", tmp_path / "o.json"), "notes.blend", "not a .blend")
    assert not (tmp_path / "o.json").exists()


def test_demo_refuses_an_out_folder_that_is_a_file(tmp_path):
    path = tmp_path / "taken"
    path.write_text("")
    assert_refused(run("demo", "--out", path), "taken", "output folder")


def test_runs_from_any_working_directory_and_folder_name(tmp_path):
    # __main__ loads the checkout as the package offset_inspector whatever its folder is called
    link = tmp_path / "checkout-under-another-name"
    link.symlink_to(ROOT, target_is_directory=True)
    result = subprocess.run([sys.executable, str(link), "diagnose", "x", "--distance", "1",
                             "--out", "d"], capture_output=True, text=True, cwd=tmp_path,
                            timeout=60)
    assert result.returncode == 2 and "x: no such file" in result.stderr


MAKE_BLEND = textwrap.dedent("""
    import json, sys
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.surface.primitive_nurbs_surface_surface_add(location=(1, 2, 3))
    bpy.context.object.data.splines[0].points[5].co = (0.3, -0.2, 1.5, 2.0)  # rational
    bpy.ops.curve.primitive_nurbs_curve_add(location=(-1, 0, 0))
    bpy.ops.mesh.primitive_cube_add()
    bpy.context.view_layer.update()
    expected = {}
    for obj in bpy.data.objects:
        if obj.type in {"SURFACE", "CURVE"}:
            spline = obj.data.splines[0]
            expected[obj.name] = {
                "kind": "bspline_surface" if obj.type == "SURFACE" else "bspline_curve",
                "count_u": spline.point_count_u, "count_v": spline.point_count_v,
                "world": [list(obj.matrix_world @ p.co.xyz) for p in spline.points],
                "weights": [p.co[3] for p in spline.points]}
    bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.mesh.primitive_cube_add()
    bpy.ops.wm.save_as_mainfile(filepath=sys.argv[2])
    json.dump(expected, open(sys.argv[3], "w"))
""")


@pytest.fixture(scope="module")
def blends(tmp_path_factory):
    folder = tmp_path_factory.mktemp("blends")
    paths = folder / "nurbs.blend", folder / "mesh_only.blend", folder / "expected.json"
    subprocess.run([sys.executable, "-c", MAKE_BLEND, *map(str, paths)], check=True,
                   capture_output=True, timeout=120, env=dict(os.environ, HOME=str(folder)))
    return paths


@needs_bpy
def test_convert_writes_every_nurbs_object_in_world_space(blends, tmp_path):
    nurbs, _, expected_path = blends
    out = tmp_path / "out.json"
    result = run("convert", nurbs, "-o", out, home=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    expected = json.loads(expected_path.read_text())
    entities = {e.name: e for e in exchange.read(out)}
    assert sorted(entities) == sorted(expected)
    for name, want in expected.items():
        entity = entities[name]
        assert entity.kind == want["kind"]
        # Blender's point index is v * count_u + u; the engine's grid is [u][v]
        world = np.array(want["world"]).reshape(want["count_v"], want["count_u"], 3)
        weights = np.array(want["weights"]).reshape(want["count_v"], want["count_u"])
        grid = entity.points if entity.kind == "bspline_surface" else entity.points[None]
        assert np.allclose(grid, world.transpose(1, 0, 2).squeeze(), rtol=0, atol=1e-6)
        got_weights = np.ones(grid.shape[:-1]) if entity.weights is None else entity.weights
        assert np.allclose(got_weights, weights.T.squeeze(), rtol=0, atol=1e-7)
    assert entities["SurfPatch"].rational


@needs_bpy
def test_convert_refuses_files_it_cannot_use(blends, tmp_path):
    nurbs, mesh_only, _ = blends
    assert_refused(run("convert", mesh_only, "-o", tmp_path / "o.json", home=tmp_path),
                   "mesh_only.blend", "no NURBS")
    truncated = tmp_path / "truncated.blend"
    truncated.write_bytes(nurbs.read_bytes()[:300])
    assert_refused(run("convert", truncated, "-o", tmp_path / "o.json", home=tmp_path),
                   "truncated.blend", "cannot open")
    assert_refused(run("convert", nurbs, "-o", tmp_path / "missing" / "o.json", home=tmp_path),
                   "cannot write")


def test_diagnose_reports_the_global_loop_of_two_faces_facing_each_other(tmp_path):
    # issue 13: two parallel faces 0.3 apart (normals facing), offset toward each other by 0.2
    # > 0.3 / 2: each offset is looped where the OTHER face comes nearer than 0.2 (its own is
    # exactly 0.2 away); the report counts one loop per offset, the PLY carries oi_loop
    pytest.importorskip("trimesh")
    import trimesh
    source = tmp_path / "faces.json"
    exchange.write(source, [flat_patch(0.0, 2.0, 0.0, True, "lower"),
                            flat_patch(1.0, 3.0, 0.3, False, "upper")])
    out = tmp_path / "out"
    result = run("diagnose", source, "--distance", "0.2", "--out", out, "--methods", "elber")
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "report.json").read_text())
    offsets = [o for o in report["objects"] if o["role"] == "offset"]
    assert len(offsets) == 2 and all("loops" not in o for o in report["objects"]
                                     if o["role"] == "base")
    tolerance = report["settings"]["tolerance"]
    for figures in offsets:
        loops = figures["loops"]
        assert loops["count"] == 1 and "share of its corners" in loops["measure"]
        # the looped part: the 1 x 1 facing the other face and a band where the other face's
        # edge is nearer than 0.2: x within sqrt(0.2^2 - 0.1^2) of it (to a mesh cell)
        band = np.sqrt(0.2 ** 2 - (0.1 + tolerance) ** 2)
        assert 1.0 + 0.9 * band < loops["area"] < 1.0 + band + 0.1
        mesh = trimesh.load(out / figures["mesh"], file_type="ply", process=False)
        vertex = mesh.metadata["_ply_raw"]["vertex"]["data"]
        looped = vertex["oi_loop"].astype(bool)
        x = np.asarray(mesh.vertices)[:, 0]
        facing = (x >= 1.0) & (x <= 2.0)
        assert looped[facing].all() and not looped[(x < 1.0 - band - 1e-9)
                                                   | (x > 2.0 + band + 1e-9)].any()
