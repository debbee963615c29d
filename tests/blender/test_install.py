"""The extension builds, validates, installs from its zip into a real bpy and registers it all."""
import pathlib
import sys
import zipfile

import pytest

EXTENSION_MODULE = "bl_ext.user_default.offset_inspector"

OPERATORS = ("convert", "import_json", "import_cad", "export_json", "export_cad", "offset",
             "exact_patches", "paint", "refresh_inspections", "shell_preview")


def test_manifest_validates(build):
    build.validate()  # raises BuildError with the tool's output


def test_zip_holds_the_extension_and_the_bundled_wheels_only(build, extension_zip):
    names = set(zipfile.ZipFile(extension_zip).namelist())
    pins = build.pinned_versions()
    wheel = f"wheels/trimesh-{pins['trimesh']}-py3-none-any.whl"
    assert {"__init__.py", "blender_manifest.toml", "registration.py", wheel} <= names
    # the CAD readers' wheels (issue 12): pure ones, and rhino3dm's for each platform
    rhino = f"wheels/rhino3dm-{pins['rhino3dm']}-cp311-cp311-"
    assert {f"wheels/pyiges-{pins['pyiges']}-py3-none-any.whl",
            f"wheels/tqdm-{pins['tqdm']}-py3-none-any.whl",
            rhino + "manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl", rhino + "win_amd64.whl",
            rhino + "macosx_14_0_universal2.whl"} <= names
    assert {n for n in names if n.startswith("wheels/")} == {
        f"wheels/{pathlib.Path(w).name}" for w in build.read_manifest()["wheels"]}
    assert {"core/formats/__init__.py", "core/formats/iges.py", "core/formats/rhino.py",
            "core/formats/trims.py"} <= names
    assert {"operators/__init__.py", "ui/panel.py", "core/splines/bspline.py",
            "bridge/shell_objects.py", "batch/__init__.py", "batch/cli.py", "batch/inputs.py",
            "batch/inspect.py", "batch/demo.py", "__main__.py"} <= names
    # every module of the engine, its sub-packages' included
    engine = {path.relative_to(build.ROOT).as_posix()
              for path in (build.ROOT / "core").rglob("*.py") if "__pycache__" not in path.parts}
    assert len(engine) > 30 and engine <= names, sorted(engine - names)
    top_level = {name.split("/")[0] for name in names}
    for excluded in ("tests", "bench", "tools", "Makefile", "requirements-dev.txt", ".ci", ".git",
                     "ruff.toml"):
        assert excluded not in top_level
    assert not any("__pycache__" in name or name.endswith(".pyc") for name in names)


def test_installs_enabled_with_its_bundled_wheel(addon, user_resources):
    import bpy
    assert addon.__name__ == EXTENSION_MODULE
    assert pathlib.Path(addon.__file__).is_relative_to(user_resources)
    assert EXTENSION_MODULE in bpy.context.preferences.addons
    python = f"python{sys.version_info[0]}.{sys.version_info[1]}"
    site = user_resources / "extensions" / ".local" / "lib" / python
    assert (site / "site-packages" / "trimesh" / "__init__.py").exists()
    for package in ("pyiges", "tqdm", "rhino3dm"):
        assert (site / "site-packages" / package / "__init__.py").exists()
    # only this platform's rhino3dm: its compiled module for Linux, none for Windows / macOS
    compiled = [p.name for p in (site / "site-packages" / "rhino3dm").iterdir()
                if p.suffix in (".so", ".pyd")]
    assert compiled and all(name.endswith(".so") and "linux" in name for name in compiled)


def test_the_bundled_readers_read_cad_files_inside_blender(addon, tmp_path):
    """The extension's own core.formats with the bundled wheels: the impeller's surfaces and a
    .3dm written by rhino3dm. (The development venv has the same pins installed: which copy
    Python finds first is not asserted here; the files installed are, above.)"""
    import importlib
    import rhino3dm
    from pyiges import examples
    iges = importlib.import_module(EXTENSION_MODULE + ".core.formats.iges")
    rhino = importlib.import_module(EXTENSION_MODULE + ".core.formats.rhino")
    entities, _ = iges.read(examples.impeller)
    assert len(entities) == 277
    model = rhino3dm.File3dm()
    model.Objects.AddSphere(rhino3dm.Sphere(rhino3dm.Point3d(0, 0, 0), 1.5))
    assert model.Write(str(tmp_path / "sphere.3dm"), 8)
    (sphere,), report = rhino.read(tmp_path / "sphere.3dm")
    assert report == [] and sphere.shape == (9, 5)


def test_every_operator_is_registered_from_the_extension(addon):
    import bpy
    for name in OPERATORS:
        cls = getattr(bpy.types, f"OFFSET_INSPECTOR_OT_{name}")
        assert cls.bl_idname == f"offset_inspector.{name}"
        assert cls.__module__.startswith(EXTENSION_MODULE + ".operators.")
        assert getattr(bpy.ops.offset_inspector, name).idname() == cls.__name__
    assert sorted(cls.bl_idname for cls in addon.operators.classes) == sorted(
        f"offset_inspector.{name}" for name in OPERATORS)
    for name in OPERATORS:  # every one changes data (or writes a file): undoable, redo panel
        assert getattr(bpy.types, f"OFFSET_INSPECTOR_OT_{name}").bl_options == {"REGISTER", "UNDO"}


def test_operator_enums_offer_the_designed_choices(addon):
    import bpy
    def identifiers(op, prop):
        return [item.identifier for item in op.get_rna_type().properties[prop].enum_items]
    assert identifiers(bpy.ops.offset_inspector.offset, "method") == [
        "ELBER", "PAIR", "EXACT", "FAROUKI", "HOSCHEK", "INDEPENDENT"]
    assert identifiers(bpy.ops.offset_inspector.paint, "diagnostic") == [
        "CURVATURE", "CUSP", "OFFSET_ERROR", "CREASE", "GAP", "ZEBRA", "DRAFT"]
    for prop in ("distance", "tolerance"):
        assert prop in bpy.ops.offset_inspector.offset.get_rna_type().properties
    assert "distance" in bpy.ops.offset_inspector.paint.get_rna_type().properties


def test_panel_is_in_the_offset_sidebar_tab(addon):
    import bpy
    panel = bpy.types.OFFSET_INSPECTOR_PT_main
    assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == \
        ("VIEW_3D", "UI", "Offset")
    assert panel.__module__ == EXTENSION_MODULE + ".ui.panel"


def test_scene_settings_follow_the_preferences_until_set(addon, scene):
    import bpy
    prefs = bpy.context.preferences.addons[EXTENSION_MODULE].preferences
    assert type(prefs).bl_idname == EXTENSION_MODULE
    settings = scene.offset_inspector
    # tolerance 0: automatic
    assert (settings.method, settings.distance, settings.tolerance) == ("ELBER", 1.0, 0.0)
    try:
        prefs.default_distance, prefs.default_tolerance = 2.5, 1e-4
        assert (settings.distance, settings.tolerance) == (2.5, pytest.approx(1e-4))
        settings.distance = -4.0
        prefs.default_distance = 3.0
        assert (settings.distance, settings.tolerance) == (-4.0, pytest.approx(1e-4))
    finally:
        prefs.property_unset("default_distance")
        prefs.property_unset("default_tolerance")
    assert prefs.default_distance == 1.0


def cli_id_is_taken(capfd):
    """Whether Blender already has a command `offset_inspector`: it warns of a duplicate."""
    import bpy
    capfd.readouterr()
    probe = bpy.utils.register_cli_command("offset_inspector", lambda argv: 0)
    bpy.utils.unregister_cli_command(probe)
    captured = capfd.readouterr()
    return 'duplicate command "offset_inspector"' in captured.out + captured.err


def test_cli_command_is_registered(addon, capfd):
    handle = addon.registration.cli_handle
    assert type(handle).__name__ == "PyCapsule" and "bpy_cli_command" in repr(handle)
    assert cli_id_is_taken(capfd)


def test_disable_unregisters_everything_and_enable_restores_it(addon, capfd):
    import bpy
    try:
        bpy.ops.preferences.addon_disable(module=EXTENSION_MODULE)
        assert not hasattr(bpy.types, "OFFSET_INSPECTOR_OT_offset")
        assert not hasattr(bpy.types, "OFFSET_INSPECTOR_PT_main")
        assert "offset_inspector" not in bpy.types.Scene.bl_rna.properties
        assert sys.modules[EXTENSION_MODULE].registration.cli_handle is None
        assert not cli_id_is_taken(capfd)
    finally:
        bpy.ops.preferences.addon_enable(module=EXTENSION_MODULE)
    assert hasattr(bpy.types, "OFFSET_INSPECTOR_OT_offset")
    assert sys.modules[EXTENSION_MODULE].registration.cli_handle is not None
    assert cli_id_is_taken(capfd)
