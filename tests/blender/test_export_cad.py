"""File > Export of CAD files (operators/export_cad.py) in the real bpy, the extension installed
from its zip: Blender's NURBS sphere and its elber offset (a result object's stored exact data)
written to STEP, IGES and .3dm in millimetres read back by the engine's readers with the
selection's numbers x 1000 (1e-12), the .3dm by rhino3dm itself too; an imported face with
holes keeps its trims through STEP; nothing exportable, an unknown suffix or a folder that does
not exist is one error naming what to do, no file made and the scene unchanged; the menu
entries."""
import re

import numpy as np
import pytest
import rhino3dm as r

from ..support import assert_same_spline, assert_same_trims
from .test_import_cad import DATA, scene_state


def selection_entities(bpy):
    from offset_inspector.bridge import nurbs_read
    return [e for obj in sorted(bpy.context.selected_objects, key=lambda o: o.name)
            for e in nurbs_read.exact_entities(obj)]


@pytest.fixture
def sphere_and_offset(bpy):
    """Blender's NURBS sphere (radius 2; its splines read as they are) and its elber offset
    (distance 0.2: a mesh object holding the exact offset), both selected: their entities."""
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=2.0)
    sphere = bpy.context.object
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.2,
                                           tolerance=1e-3) == {'FINISHED'}
    (result,) = bpy.context.selected_objects
    assert result.type == 'MESH'
    sphere.select_set(True)
    entities = selection_entities(bpy)
    assert sorted(e.meta.get("method", "") for e in entities) == ["", "elber"]
    return entities


@pytest.mark.parametrize("suffix", [".stp", ".igs", ".3dm"])
def test_the_sphere_and_its_offset_export_in_millimetres(bpy, sphere_and_offset, tmp_path,
                                                         suffix, capfd):
    from offset_inspector.core.formats import cad
    path = tmp_path / f"sphere{suffix}"
    assert bpy.ops.offset_inspector.export_cad(filepath=str(path),
                                               units='MILLIMETRES') == {'FINISHED'}
    back, report = cad.read(path)
    assert report == [] and len(back) == 2
    for written, read in zip(sphere_and_offset, back, strict=True):
        # OpenNURBS keeps no end knots: the sphere's unclamped ends are not in the .3dm
        assert_same_spline(cad.scaled(written, 1000.0), read, end_knots=suffix != ".3dm")
        assert read.meta["units"] == "mm" and read.meta["unit_scale"] == 1e-3
    assert f"Wrote 2 entities to {path} (units: mm, scene units x 1000)" in capfd.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file left
    if suffix == ".3dm":  # rhino3dm reads OpenNURBS surfaces in millimetres: the same net and
        # the same points on the surface
        model = r.File3dm.Read(str(path))
        assert model.Settings.ModelUnitSystem == r.UnitSystem.Millimeters
        surfaces = [o.Geometry for o in model.Objects]
        assert len(surfaces) == 2
        for written, surface in zip(sphere_and_offset, surfaces, strict=True):
            net = surface.Points
            controls = [[net.GetControlPoint(i, j) for j in range(net.CountV)]
                        for i in range(net.CountU)]
            homogeneous = np.array([[(c.X, c.Y, c.Z, c.W) for c in row] for row in controls])
            expected = 1000.0 * written.points
            scale = np.abs(expected).max()
            assert np.abs(homogeneous[..., :3] / homogeneous[..., 3:] - expected).max() <= \
                1e-12 * scale
            weights = 1.0 if written.weights is None else written.weights
            assert np.abs(homogeneous[..., 3] - weights).max() <= 1e-12
            (u0, u1), (v0, v1) = written.domain
            # inside the domain (OpenNURBS's PointAt gives (0, 0, 0) at the sphere's corner
            # (2, 5), on its pole)
            u, v = np.meshgrid(np.linspace(u0, u1, 9)[1:-1], np.linspace(v0, v1, 11)[1:-1],
                               indexing="ij")
            on_theirs = [surface.PointAt(a, b) for a, b in zip(u.ravel(), v.ravel())]
            theirs = np.array([(p.X, p.Y, p.Z) for p in on_theirs])
            ours = 1000.0 * written.evaluate(u.ravel(), v.ravel())
            assert np.abs(theirs - ours).max() <= 1e-12 * scale


def test_an_imported_face_keeps_its_holes_through_step(bpy, tmp_path):
    from offset_inspector.core.formats import cad, step
    assert bpy.ops.offset_inspector.import_cad(filepath=str(DATA / "trimmed_occ.stp")) == {
        'FINISHED'}
    (entity,) = selection_entities(bpy)
    path = tmp_path / "holes.step"
    assert bpy.ops.offset_inspector.export_cad(filepath=str(path),
                                               units='INCHES') == {'FINISHED'}
    (back,), report = step.read(path)
    assert report == [] and back.meta["units"] == "in"
    assert_same_spline(cad.scaled(entity, 1 / 0.0254), back)
    assert_same_trims(entity, back)


@pytest.mark.parametrize("name, message", [
    ("model.obj", "choose a file name ending in .igs, .iges, .stp, .step, .3dm"),
    ("missing/model.stp", "no such folder: choose an existing folder"),
])
def test_a_bad_target_is_refused_before_any_work(bpy, tmp_path, name, message):
    bpy.ops.surface.primitive_nurbs_surface_sphere_add()
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match=re.escape(message)):
        bpy.ops.offset_inspector.export_cad(filepath=str(tmp_path / name))
    assert scene_state(bpy) == before and list(tmp_path.iterdir()) == []


def test_nothing_exportable_is_refused(bpy, tmp_path):
    bpy.ops.mesh.primitive_cube_add()  # a mesh: no splines, nothing stored
    bpy.ops.object.select_all(action='SELECT')
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match="Select NURBS surfaces or curves"):
        bpy.ops.offset_inspector.export_cad(filepath=str(tmp_path / "out.igs"))
    assert scene_state(bpy) == before and list(tmp_path.iterdir()) == []


def test_file_export_has_an_entry_per_format(bpy, addon):
    export_cad = addon.operators.export_cad
    assert export_cad.menu_export in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()
    assert [label for label, _ in export_cad.MENU_ENTRIES] == [
        "IGES (.igs, .iges)", "STEP (.stp, .step)", "Rhino (.3dm)"]
    assert export_cad.EXPORT_CAD == "offset_inspector.export_cad"
    assert set(export_cad.UNIT_NAMES.values()) == set(addon.core.formats.cad.WRITTEN_UNITS)


def test_a_scene_in_millimetres_exports_its_numbers_as_they_are(bpy, tmp_path):
    """unit_settings.scale_length 0.001 (a Blender unit is a millimetre; Blender keeps it as
    the float32 0.0010000000475): a millimetre file holds the scene's own numbers, a metre
    file a thousandth of them."""
    from offset_inspector.core.formats import cad
    settings = bpy.context.scene.unit_settings
    before, settings.scale_length = settings.scale_length, 0.001
    try:  # (the scene fixture does not reset the unit settings)
        bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=2.0)
        (sphere,) = selection_entities(bpy)
        for units, factor in (("MILLIMETRES", 1.0), ("METRES", 0.001)):
            path = tmp_path / f"sphere.{units.lower()}.igs"
            assert bpy.ops.offset_inspector.export_cad(filepath=str(path),
                                                       units=units) == {'FINISHED'}
            (back,), _ = cad.read(path)
            assert_same_spline(cad.scaled(sphere, factor), back)
    finally:
        settings.scale_length = before
