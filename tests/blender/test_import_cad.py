"""File > Import of CAD files (operators/import_cad.py) in the real bpy, the extension installed
from its zip: pyiges's impeller (IGES, millimetres) becomes 277 objects (247 on B-spline
surfaces, 30 on surfaces of revolution) with their trims kept
on them, scaled to the scene's metres; a .3dm written by rhino3dm; the teapot as STEP written
by OpenCASCADE (tests/data/teapot_occ.stp) as 32 objects in one undo step, and a STEP face with
its holes (tests/data/trimmed_occ.stp) keeping its trims; the menu entries; a corrupted file is
one error and the scene is unchanged; the import is one undo step."""
import pathlib
import re
import time

import numpy as np
import pytest
import rhino3dm as r
from pyiges import examples

IMPELLER = pathlib.Path(examples.impeller)
DATA = pathlib.Path(__file__).resolve().parents[1] / "data"


def scene_state(bpy):
    return (sorted(o.name for o in bpy.data.objects), len(bpy.data.curves),
            len(bpy.data.meshes))


def stored(obj):
    from offset_inspector.bridge import nurbs_read
    return nurbs_read.load(obj)


def test_the_impeller_imports_with_its_trims(bpy, capfd):
    from offset_inspector.core.formats import iges
    started = time.perf_counter()
    assert bpy.ops.offset_inspector.import_cad(filepath=str(IMPELLER)) == {'FINISHED'}
    seconds = time.perf_counter() - started
    objects = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    read, report = iges.read(IMPELLER)
    assert len(objects) == len(bpy.data.objects) == 277
    kinds = {o.type for o in objects}
    assert kinds <= {"SURFACE", "MESH"}
    by_name = {e.name: e for e in read}
    for obj in objects:
        (entity,) = stored(obj)
        source = by_name[entity.name]
        assert entity.meta["scale_to_scene"] == 0.001 and entity.meta["units"] == "mm"
        assert np.allclose(entity.points, source.points * 0.001, rtol=1e-12, atol=1e-15)
        assert len(entity.trims) == len(source.trims)
        for a, b in zip(entity.trims, source.trims, strict=True):
            assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b, strict=True))
    out = capfd.readouterr()
    text = out.out + out.err
    assert f"Imported 277 object(s) from {IMPELLER}, mm scaled x 0.001 to the scene's units" in text
    assert all(line in text for line in report)
    counts = {kind: sum(o.type == kind for o in objects) for kind in sorted(kinds)}
    print(f"impeller: 277 objects {counts} in {seconds:.2f} s")


@pytest.fixture
def small_3dm(tmp_path):
    path = tmp_path / "small.3dm"
    model = r.File3dm()
    model.Settings.ModelUnitSystem = r.UnitSystem.Meters
    circle = r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0.5, 0.5, 0), 0.25))
    for geometry, name in ((r.Brep.CreateTrimmedPlane(r.Plane.WorldXY(), circle), "disc"),
                           (r.Sphere(r.Point3d(1, 2, 3), 2.0).ToNurbsSurface(), "sphere"),
                           (circle, "circle")):
        attributes = r.ObjectAttributes()
        attributes.Name = name
        model.Objects.Add(geometry, attributes)
    model.Objects.AddPoint(r.Point3d(1, 1, 1))
    assert model.Write(str(path), 8)
    return path


def test_a_rhino_file_imports(bpy, small_3dm, capfd):
    from offset_inspector.core.formats import rhino
    assert bpy.ops.offset_inspector.import_cad(filepath=str(small_3dm)) == {'FINISHED'}
    objects = {o.name: o for o in bpy.context.selected_objects}
    assert sorted(objects) == ["circle", "disc.face0", "sphere"]
    assert objects["sphere"].type == "SURFACE" and objects["circle"].type == "CURVE"
    read = {e.name: e for e in rhino.read(small_3dm)[0]}
    (disc,) = stored(objects["disc.face0"])
    assert "scale_to_scene" not in disc.meta  # metres: nothing to scale
    assert np.array_equal(disc.points, read["disc.face0"].points)
    assert [len(loop) for loop in disc.trims] == [len(loop) for loop in read["disc.face0"].trims]
    out = capfd.readouterr()
    assert "skipped 1 x Point: not geometry the engine reads" in out.out + out.err


@pytest.mark.parametrize("name, content, message", [
    ("cut.igs", None, "truncated"),
    ("text.stp", "hello\n", "text.stp"),
    ("bad.3dm", "3D Geometry File Format  garbage", "bad.3dm"),
])
def test_a_bad_file_is_refused_and_the_scene_unchanged(bpy, tmp_path, name, content, message):
    bpy.ops.surface.primitive_nurbs_surface_sphere_add()
    path = tmp_path / name
    if content is None:  # the impeller, cut at a line after its first half
        lines = IMPELLER.read_text(encoding="latin-1").splitlines(keepends=True)
        path.write_text("".join(lines[:len(lines) // 2]), encoding="latin-1")
    else:
        path.write_text(content)
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match=re.escape(message)):
        bpy.ops.offset_inspector.import_cad(filepath=str(path))
    assert scene_state(bpy) == before


def test_the_import_is_one_undo_step(bpy, small_3dm):
    bpy.ops.ed.undo_push(message="before")
    before = scene_state(bpy)
    assert bpy.ops.offset_inspector.import_cad('EXEC_DEFAULT', True,
                                               filepath=str(small_3dm)) == {'FINISHED'}
    assert scene_state(bpy) != before
    with bpy.context.temp_override(window=bpy.context.window_manager.windows[0]):
        assert bpy.ops.ed.undo() == {'FINISHED'}
    assert scene_state(bpy) == before


def test_the_teapot_from_step_is_32_objects_in_one_undo_step(bpy):
    from offset_inspector.core.formats import step
    bpy.ops.ed.undo_push(message="before")
    before = scene_state(bpy)
    path = DATA / "teapot_occ.stp"
    assert bpy.ops.offset_inspector.import_cad('EXEC_DEFAULT', True,
                                               filepath=str(path)) == {'FINISHED'}
    objects = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    assert len(objects) == len(bpy.data.objects) - len(before[0]) == 32
    read, _ = step.read(path)
    by_name = {e.name: e for e in read}
    for obj in objects:
        (entity,) = stored(obj)
        assert entity.meta["scale_to_scene"] == 0.001 and entity.meta["units"] == "mm"
        assert np.allclose(entity.points, by_name[entity.name].points * 0.001, rtol=1e-12,
                           atol=1e-15)
    with bpy.context.temp_override(window=bpy.context.window_manager.windows[0]):
        assert bpy.ops.ed.undo() == {'FINISHED'}
    assert scene_state(bpy) == before


def test_a_step_face_with_holes_keeps_its_trims(bpy):
    from offset_inspector.core.formats import step
    path = DATA / "trimmed_occ.stp"
    assert bpy.ops.offset_inspector.import_cad(filepath=str(path)) == {'FINISHED'}
    (obj,) = bpy.context.selected_objects
    (entity,) = stored(obj)
    (source,), _ = step.read(path)
    assert [len(loop) for loop in entity.trims] == [len(loop) for loop in source.trims] == [4, 5, 1]
    for a, b in zip(entity.trims, source.trims, strict=True):
        assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b, strict=True))


def test_file_import_has_an_entry_per_format(bpy, addon):
    import_cad = addon.operators.import_cad
    draw = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert import_cad.menu_import in draw
    assert [label for label, _ in import_cad.MENU_ENTRIES] == [
        "IGES (.igs, .iges)", "STEP (.stp, .step)", "Rhino (.3dm)"]
    assert import_cad.IMPORT_CAD == "offset_inspector.import_cad"
