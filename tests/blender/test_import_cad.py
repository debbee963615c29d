"""File > Import of CAD files (operators/import_cad.py) in the real bpy, the extension installed
from its zip: pyiges's impeller (IGES, millimetres) becomes 277 objects (247 on B-spline
surfaces, 30 on surfaces of revolution) with their trims kept on them, scaled to the scene's
metres, every face (all are trimmed) a mesh of its trimmed region whose area is the exact
trimmed area; a .3dm written by rhino3dm (its untrimmed sphere a SURFACE object, its trimmed
disc a mesh, or a NURBS object with trimmed_as NURBS); the teapot as STEP written by OpenCASCADE
(tests/data/teapot_occ.stp) as 32 objects in one undo step, and a STEP face with its holes
(tests/data/trimmed_occ.stp) keeping its trims and showing its holes (no triangle of the mesh
near a point inside a hole), offset by elber with the trims carried over; the menu entries;
Export, Shell Preview and Paint on an imported trimmed mesh; a corrupted file is one error and
the scene is unchanged; the import is one undo step with the window manager's progress bar going
to its end."""
import pathlib
import re
import time

import numpy as np
import pytest
import rhino3dm as r
from pyiges import examples

from ..core.formats.test_step_file import trimmed_area
from ..support import assert_same_trims

IMPELLER = pathlib.Path(examples.impeller)
DATA = pathlib.Path(__file__).resolve().parents[1] / "data"


def scene_state(bpy):
    return (sorted(o.name for o in bpy.data.objects), len(bpy.data.curves),
            len(bpy.data.meshes))


def stored(obj):
    from offset_inspector.bridge import nurbs_read
    return nurbs_read.load(obj)


def mesh_area(obj):
    """The area of a mesh object's faces in world space (its triangles' cross products)."""
    mesh = obj.data
    co = np.zeros(3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3) @ np.array(obj.matrix_world)[:3, :3].T
    mesh.calc_loop_triangles()
    corners = np.zeros(3 * len(mesh.loop_triangles), dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", corners)
    a, b, c = (co[corners.reshape(-1, 3)[:, k]] for k in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()


def test_the_impeller_imports_with_its_trims(bpy, capfd):
    from offset_inspector.core.formats import iges
    started = time.perf_counter()
    assert bpy.ops.offset_inspector.import_cad(filepath=str(IMPELLER)) == {'FINISHED'}
    seconds = time.perf_counter() - started
    objects = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    read, report = iges.read(IMPELLER)
    assert len(objects) == len(bpy.data.objects) == 277
    kinds = {o.type for o in objects}
    assert kinds == {"MESH"}  # every face of the impeller is trimmed: shown cut along its trims
    by_name = {e.name: e for e in read}
    cut = 0
    for obj in objects:
        (entity,) = stored(obj)
        source = by_name[entity.name]
        assert entity.meta["scale_to_scene"] == 0.001 and entity.meta["units"] == "mm"
        assert np.allclose(entity.points, source.points * 0.001, rtol=1e-12, atol=1e-15)
        assert len(entity.trims) == len(source.trims)
        for a, b in zip(entity.trims, source.trims, strict=True):
            assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b, strict=True))
        exact = trimmed_area(entity, spans=2, nodes=8)
        assert mesh_area(obj) == pytest.approx(exact, rel=0.01), obj.name
        cut += exact < 0.99 * trimmed_area(entity, untrimmed=True, spans=2, nodes=8)
    assert cut > 100  # the trims cut away real parts of most faces: the areas tell them apart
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
    assert objects["disc.face0"].type == "MESH"  # trimmed: its trimmed region, a disc
    read = {e.name: e for e in rhino.read(small_3dm)[0]}
    (disc,) = stored(objects["disc.face0"])
    assert "scale_to_scene" not in disc.meta  # metres: nothing to scale
    assert np.array_equal(disc.points, read["disc.face0"].points)
    assert [len(loop) for loop in disc.trims] == [len(loop) for loop in read["disc.face0"].trims]
    out = capfd.readouterr()
    assert "skipped 1 x Point: not geometry the engine reads" in out.out + out.err


def test_trimmed_as_nurbs_keeps_an_editable_nurbs_object(bpy, small_3dm):
    assert bpy.ops.offset_inspector.import_cad(filepath=str(small_3dm),
                                               trimmed_as='NURBS') == {'FINISHED'}
    objects = {o.name: o for o in bpy.context.selected_objects}
    assert objects["disc.face0"].type == objects["sphere"].type == "SURFACE"
    (disc,) = stored(objects["disc.face0"])
    assert len(disc.trims) == 1  # shown untrimmed, the trims kept in the stored data


def test_a_trimmed_face_imported_from_json_is_a_mesh_too(bpy, small_3dm, tmp_path):
    from offset_inspector.core.formats import exchange, rhino
    path = tmp_path / "disc.json"
    exchange.write(path, [e for e in rhino.read(small_3dm)[0] if e.name == "disc.face0"])
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    (obj,) = bpy.context.selected_objects
    assert obj.type == "MESH"
    assert mesh_area(obj) == pytest.approx(np.pi * 0.25 ** 2, rel=0.01)  # the disc, not the plane
    assert bpy.ops.offset_inspector.import_json(filepath=str(path),
                                               trimmed_as='NURBS') == {'FINISHED'}
    assert bpy.context.object.type == "SURFACE"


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


def test_a_step_face_with_holes_keeps_its_trims_and_shows_its_holes(bpy):
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree
    from offset_inspector.core.formats import step, trims
    from offset_inspector.core.inspection.trimmed_mesh import inside_loops
    path = DATA / "trimmed_occ.stp"
    assert bpy.ops.offset_inspector.import_cad(filepath=str(path)) == {'FINISHED'}
    (obj,) = bpy.context.selected_objects
    assert obj.type == "MESH"
    (entity,) = stored(obj)
    (source,), _ = step.read(path)
    assert [len(loop) for loop in entity.trims] == [len(loop) for loop in source.trims] == [4, 5, 1]
    for a, b in zip(entity.trims, source.trims, strict=True):
        assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b, strict=True))
    assert mesh_area(obj) == pytest.approx(trimmed_area(entity), rel=0.01)
    tree = BVHTree.FromObject(obj, bpy.context.evaluated_depsgraph_get())

    def distance_to_mesh(uv):
        points = entity.evaluate(uv[:, 0], uv[:, 1])
        return np.array([tree.find_nearest(Vector(p))[3] for p in points])

    for hole in entity.trims[1:]:  # points well inside each hole: no triangle near them
        boundary = trims.loop_polygon(hole)
        centre = boundary.mean(axis=0)
        uv = np.r_[[centre], centre + 0.5 * (boundary - centre)]
        uv = uv[inside_loops(uv, boundary, np.roll(boundary, -1, axis=0))]
        assert len(uv) > 4
        # how far each is from the hole's edge on the surface (the mesh's edge follows it)
        edge = entity.evaluate(boundary[:, 0], boundary[:, 1])
        points = entity.evaluate(uv[:, 0], uv[:, 1])
        to_edge = np.linalg.norm(points[:, None] - edge[None], axis=2).min(axis=1)
        assert np.all(distance_to_mesh(uv) > 0.5 * to_edge)
    outer = trims.loop_polygon(entity.trims[0])  # and the kept region is there
    kept = np.random.default_rng(5).uniform(outer.min(axis=0), outer.max(axis=0), (200, 2))
    loops = [trims.loop_polygon(loop) for loop in entity.trims]
    a = np.concatenate(loops)
    b = np.concatenate([np.roll(p, -1, axis=0) for p in loops])
    kept = kept[inside_loops(kept, a, b)]
    assert len(kept) > 50
    size = np.ptp(entity.points.reshape(-1, 3), axis=0).max()
    assert np.all(distance_to_mesh(kept) < 1e-2 * size)


def test_an_imported_trimmed_mesh_offsets_by_elber_with_its_trims(bpy):
    assert bpy.ops.offset_inspector.import_cad(filepath=str(DATA / "trimmed_occ.stp")) \
        == {'FINISHED'}
    (source,) = stored(bpy.context.object)
    size = np.ptp(source.points.reshape(-1, 3), axis=0).max()
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.05 * size,
                                           tolerance=1e-3 * size) == {'FINISHED'}
    (obj,) = bpy.context.selected_objects
    assert obj.type == "MESH" and obj.name != source.name
    (result,) = stored(obj)
    assert result.meta["trims_from_source"] is True
    assert [len(loop) for loop in result.trims] == [len(loop) for loop in source.trims]
    for a, b in zip(result.trims, source.trims, strict=True):
        assert all(np.array_equal(x.points, y.points) for x, y in zip(a, b, strict=True))
    area = mesh_area(obj)  # the offset's mesh is cut along the same trims
    assert area == pytest.approx(trimmed_area(result), rel=0.01)
    assert area < 0.99 * trimmed_area(result, untrimmed=True)


def test_an_imported_trimmed_mesh_paints_exports_and_previews_its_shell(bpy, tmp_path):
    """The operators reading a selection take the trimmed mesh's stored data as they take a
    NURBS object's: Paint Diagnostic, File > Export (the trims written and read back), Shell
    Preview."""
    from offset_inspector.bridge import shell_objects
    from offset_inspector.core.formats import cad
    assert bpy.ops.offset_inspector.import_cad(filepath=str(DATA / "trimmed_occ.stp")) \
        == {'FINISHED'}
    obj = bpy.context.object
    (source,) = stored(obj)
    path = tmp_path / "face.stp"
    assert bpy.ops.offset_inspector.export_cad(filepath=str(path),
                                               units='METRES') == {'FINISHED'}
    (back,), _ = cad.read(path)
    assert_same_trims(source, back)
    assert bpy.ops.offset_inspector.shell_preview() == {'FINISHED'}
    shells = [o for o in bpy.data.objects if shell_objects.is_shell(o)]
    assert [shell_objects.shell_sources(o) for o in shells] == [[obj.name]]
    obj.hide_set(False)  # the preview hides its source behind the shell
    for other in bpy.data.objects:
        other.select_set(other == obj)
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    assert f"{obj.name} inspection" in bpy.data.objects  # painted: hidden behind its mesh


def test_the_import_shows_the_progress_bar_to_its_end(bpy, addon, monkeypatch, small_3dm):
    """The operator's Progress (the window manager's progress_begin / update / end around the
    work, operators.common) wrapped to record what the real one is given."""
    common = addon.operators.common
    seen = []

    class Recorded(common.Progress):
        def __enter__(self):
            seen.append("begin")
            return super().__enter__()

        def update(self, fraction, message=None):
            seen.append(fraction)
            super().update(fraction, message)

        def __exit__(self, *exc):
            seen.append("end")
            return super().__exit__(*exc)

    monkeypatch.setattr(addon.operators.import_cad, "Progress", Recorded)
    assert bpy.ops.offset_inspector.import_cad(filepath=str(small_3dm)) == {'FINISHED'}
    assert seen[0] == "begin" and seen[-1] == "end" and seen[-2] == 1.0
    fractions = seen[1:-1]
    assert fractions == sorted(fractions) and len(fractions) > 3
    assert any(0.8 < f < 1.0 for f in fractions)  # the planning (the trimmed meshes) moves it


def test_file_import_has_an_entry_per_format(bpy, addon):
    import_cad = addon.operators.import_cad
    draw = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert import_cad.menu_import in draw
    assert [label for label, _ in import_cad.MENU_ENTRIES] == [
        "IGES (.igs, .iges)", "STEP (.stp, .step)", "Rhino (.3dm)"]
    assert import_cad.IMPORT_CAD == "offset_inspector.import_cad"
