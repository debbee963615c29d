"""The paint operator in the real bpy: the inspection mesh of a converted Blender NURBS sphere
holds the exact diagnostic values, its colours and range; the 3D views show attribute colour;
refusals leave the scene as it was."""
import numpy as np
import pytest

RADIUS = 2.0


@pytest.fixture
def sphere(bpy):
    """Blender's NURBS sphere primitive (an exact rational sphere), converted."""
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=RADIUS, location=(1.0, -2.0, 0.5))
    bpy.ops.offset_inspector.convert()
    return bpy.context.object


def attribute(mesh, name):
    data = mesh.attributes[name]
    width = {"FLOAT_COLOR": 4, "FLOAT_VECTOR": 3}.get(data.data_type, 1)
    dtype = bool if data.data_type == "BOOLEAN" else float
    values = np.zeros(len(data.data) * width, dtype=dtype)
    data.data.foreach_get({"FLOAT_COLOR": "color", "FLOAT_VECTOR": "vector"}.get(
        data.data_type, "value"), values)
    return (data.data_type, data.domain), values.reshape(len(data.data), -1).squeeze()


def scene_state(bpy):
    return (sorted(bpy.data.objects.keys()), len(bpy.data.meshes),
            sorted((o.name, o.hide_get()) for o in bpy.context.view_layer.objects))


def test_curvature_of_a_blender_sphere_is_exact_and_coloured(bpy, sphere):
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    inspection = bpy.data.objects[f"{sphere.name} inspection"]
    mesh = inspection.data
    assert bpy.context.selected_objects == [inspection] and sphere.hide_get()
    kinds, gauss = attribute(mesh, "oi_gauss")
    assert kinds == ("FLOAT", "POINT") and len(gauss) == len(mesh.vertices)
    _, degenerate = attribute(mesh, "oi_degenerate")
    centre = np.array(sphere.location)
    positions = np.array([v.co for v in mesh.vertices])
    poles = np.isclose(np.abs(positions[:, 2] - centre[2]), RADIUS, atol=1e-5)
    assert np.array_equal(degenerate, poles) and poles.any()
    # Blender keeps the control points in float32: a sphere to ~1e-6; the poles a step into
    # the surface (finite)
    assert np.allclose(gauss, RADIUS ** -2, rtol=1e-5, atol=0)
    _, mean = attribute(mesh, "oi_mean")
    assert np.allclose(np.abs(mean), 1 / RADIUS, rtol=1e-5, atol=0)
    for name in ("oi_kmin", "oi_kmax"):
        assert np.allclose(np.abs(attribute(mesh, name)[1]), 1 / RADIUS, rtol=1e-5, atol=0)
    assert np.allclose(np.linalg.norm(positions - centre, axis=1), RADIUS, rtol=1e-6)
    kinds, patch = attribute(mesh, "oi_patch")
    assert kinds == ("INT", "FACE") and set(patch.astype(int)) == set(range(int(patch.max()) + 1))
    # colour: the shown attribute through its map, the range stored on the mesh
    kinds, rgba = attribute(mesh, "oi_color")
    assert kinds == ("FLOAT_COLOR", "POINT")
    assert mesh.color_attributes.active_color.name == "oi_color"
    assert mesh["oi_diagnostic"] == "oi_gauss"
    assert mesh["oi_range_min"] == pytest.approx(-mesh["oi_range_max"], rel=1e-12)
    assert mesh["oi_range_max"] == pytest.approx(RADIUS ** -2, rel=1e-5)
    from offset_inspector.core.inspection import scales
    expected, scale = scales.colour("oi_gauss", gauss)
    assert np.allclose(rgba, expected, atol=1e-4)
    kept = scales.Scale.from_json(mesh["oi_scale"])  # kept for the panel's legend
    assert (kept.kind, kept.centre, kept.below, kept.above) == ("diverging", 0.0, 0, 0)
    assert (kept.lo, kept.hi) == pytest.approx((scale.lo, scale.hi), rel=1e-6)
    assert bpy.context.scene.display.shading.color_type == 'VERTEX'


def test_every_3d_view_shows_attribute_colour_and_paints_accumulate(bpy, sphere):
    screen = bpy.data.screens["Layout"]
    views = [a.spaces.active for a in screen.areas if a.type == 'VIEW_3D']
    assert views
    for view in views:
        view.shading.type, view.shading.color_type = 'WIREFRAME', 'MATERIAL'
    with bpy.context.temp_override(screen=screen):
        assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    assert all((v.shading.type, v.shading.color_type) == ('SOLID', 'VERTEX') for v in views)
    inspection = bpy.data.objects[f"{sphere.name} inspection"]
    # painting the inspection mesh again paints its source's diagnostics onto the same object
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=RADIUS) == {'FINISHED'}
    assert bpy.data.objects[f"{sphere.name} inspection"] == inspection
    mesh = inspection.data
    # Blender's sphere has inward normals (mean curvature > 0): d = +r folds onto the centre
    _, cusp = attribute(mesh, "oi_cusp")
    assert np.allclose(cusp, 1.0, rtol=1e-5)
    assert "oi_gauss" in mesh.attributes and mesh["oi_diagnostic"] == "oi_cusp"
    assert bpy.ops.offset_inspector.paint(diagnostic='DRAFT',
                                          pull_direction=(0, 0, 1)) == {'FINISHED'}
    _, draft = attribute(mesh, "oi_draft_deg")
    positions = np.array([v.co for v in mesh.vertices]) - np.array(sphere.location)
    expected = -np.degrees(np.arcsin(np.clip(positions[:, 2] / RADIUS, -1, 1)))  # inward normals
    assert np.allclose(draft, expected, atol=2e-3)


def test_a_changed_source_rebuilds_its_inspection_mesh_without_stale_attributes(bpy, sphere):
    """The source's data replaced by the same sphere with u and v swapped: as many vertices
    and faces, but in another order (and the normals flipped): painting again rebuilds the
    mesh, and the curvature painted on the old one goes."""
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.inspection import diagnostics
    from offset_inspector.core.splines.bspline import BSplineSurface

    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    (old,) = nurbs_read.load(sphere)
    swapped = BSplineSurface(old.degree[::-1], old.knots[::-1], old.points.transpose(1, 0, 2),
                             None if old.weights is None else old.weights.T, name=old.name,
                             meta=old.meta)
    nurbs_read.store(sphere, [swapped])
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=RADIUS) == {'FINISHED'}
    mesh = bpy.data.objects[f"{sphere.name} inspection"].data
    expected = diagnostics.inspection_mesh([swapped]).mesh
    assert len(mesh.vertices) == len(expected.vertices)
    corners = np.zeros(len(mesh.loops), dtype=np.int32)
    mesh.loops.foreach_get("vertex_index", corners)
    assert np.array_equal(corners, expected.faces.reshape(-1))
    positions = np.array([v.co for v in mesh.vertices])
    assert np.allclose(positions, expected.vertices, atol=1e-5)
    assert "oi_gauss" not in mesh.attributes and "oi_cusp" in mesh.attributes
    _, cusp = attribute(mesh, "oi_cusp")
    assert np.allclose(cusp, -1.0, rtol=1e-5)  # swapped: outward normals, d = r grows it
    # the same counts and order, one control point moved: rebuilt too, the cusps go
    moved = BSplineSurface(swapped.degree, swapped.knots, swapped.points.copy(),
                           swapped.weights, name=old.name, meta=old.meta)
    moved.points[2, 2] += 0.3
    nurbs_read.store(sphere, [moved])
    assert bpy.ops.offset_inspector.paint(diagnostic='DRAFT') == {'FINISHED'}
    assert "oi_cusp" not in mesh.attributes and "oi_draft_deg" in mesh.attributes
    positions = np.array([v.co for v in mesh.vertices])
    assert np.allclose(positions, diagnostics.inspection_mesh([moved]).mesh.vertices, atol=1e-5)


def test_the_cusp_map_follows_the_panel_distance_while_dragging(bpy, sphere):
    """Blender's sphere (inward normals, k = 1/r): d * kappa = d / r. Setting the panel's
    distance (what dragging does) repaints a painted cusp map at the new distance, its colours
    and range too; a mesh showing another diagnostic is left alone."""
    from offset_inspector.core.inspection import scales
    settings = bpy.context.scene.offset_inspector
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=RADIUS) == {'FINISHED'}
    mesh = bpy.data.objects[f"{sphere.name} inspection"].data
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=1.0, location=(9.0, 0.0, 0.0))
    bpy.ops.offset_inspector.convert()
    other = bpy.context.object
    assert bpy.ops.offset_inspector.paint(diagnostic='CURVATURE') == {'FINISHED'}
    other_mesh = bpy.data.objects[f"{other.name} inspection"].data
    other_colours = attribute(other_mesh, "oi_color")[1]
    for distance in (0.5 * RADIUS, -1.5 * RADIUS):
        settings.distance = distance
        _, cusp = attribute(mesh, "oi_cusp")
        assert np.allclose(cusp, distance / RADIUS, rtol=1e-5)
        expected, scale = scales.colour("oi_cusp", cusp)
        assert np.allclose(attribute(mesh, "oi_color")[1], expected, atol=1e-6)
        assert (mesh["oi_range_min"], mesh["oi_range_max"]) == pytest.approx((scale.lo,
                                                                              scale.hi))
        assert scales.Scale.from_json(mesh["oi_scale"]).hi == pytest.approx(scale.hi)
    assert np.array_equal(attribute(other_mesh, "oi_color")[1], other_colours)
    assert other_mesh["oi_diagnostic"] == "oi_gauss"


def test_a_trimmed_cusp_map_follows_the_distance_over_its_trims_only(bpy, addon):
    """Exact offset pieces (Bastl et al., Example 3 on a 1 x 1 grid) in one object: the cusp
    map's range, painted and after a slider step, is that of the vertices inside the trims."""
    from offset_inspector.core import offset
    from offset_inspector.core.inspection import scales
    from offset_inspector.core.methods.bastl import quadratic_spline
    surface = quadratic_spline.example3_surface()
    pieces = [r for r in offset.offset([surface], "exact", 0.1, None, grid=(1, 1))
              if r.meta.get("method") == "exact"]
    obj = bpy.data.objects.new("pieces", bpy.data.meshes.new("pieces"))
    bpy.context.scene.collection.objects.link(obj)
    addon.bridge.nurbs_read.store(obj, pieces)
    addon.bridge.entity_objects.select_only(bpy.context, [obj])
    assert bpy.ops.offset_inspector.paint(diagnostic='CUSP', distance=0.1) == {'FINISHED'}
    mesh = bpy.data.objects["pieces inspection"].data
    _, trimmed = attribute(mesh, "oi_trimmed")
    assert trimmed.any() and not trimmed.all()
    for distance in (None, -20.0):  # -20: d * kappa up to 2.3185 inside, 2.3187 outside
        if distance is not None:
            bpy.context.scene.offset_inspector.distance = distance
        _, cusp = attribute(mesh, "oi_cusp")
        scale = scales.colour("oi_cusp", cusp, ~trimmed)[1]
        assert (mesh["oi_range_min"], mesh["oi_range_max"]) == pytest.approx((scale.lo,
                                                                              scale.hi))
    everywhere = scales.colour("oi_cusp", cusp)[1]
    assert everywhere.hi > scale.hi * (1 + 1e-5)  # the extrapolated corners would stretch it


def test_zebra_light_lines_follow_the_view_unless_given_a_direction(bpy, sphere):
    """The stripes are the exact reflection lines of the sphere (normals (p - c) / r): by
    default of light lines in the view's picture plane, inclined ZEBRA_TILT_DEG from its
    vertical; with stripes_follow_view off, of lines along stripe_direction."""
    import json
    from offset_inspector.bridge import inspection, render, zebra_shader
    from offset_inspector.core.inspection import diagnostics

    view, up = inspection.view_frame(bpy.context, [-c for c in render.VIEW_DIRECTION])
    assert up is not None and abs(np.dot(view, up)) < 1e-6  # the 3D view's own frame
    centre = np.array(sphere.location)
    stripes = {}
    for follow in (True, False):
        assert bpy.ops.offset_inspector.paint(diagnostic='ZEBRA', stripes_follow_view=follow,
                                              stripe_direction=(0, 0, 1)) == {'FINISHED'}
        mesh = bpy.data.objects[f"{sphere.name} inspection"].data
        positions = np.array([v.co for v in mesh.vertices])
        axis = (diagnostics.picture_plane_direction(view, diagnostics.ZEBRA_TILT_DEG, up) if follow
                else (0.0, 0.0, 1.0))
        normals = (positions - centre) / RADIUS
        expected = diagnostics.zebra(normals, view, axis)
        stripes[follow] = (normals, attribute(mesh, "oi_zebra")[1], axis)
        assert np.allclose(stripes[follow][1], expected, atol=1e-3)  # float32 positions
        # the same light per pixel for Material Preview / EEVEE / Cycles (bridge.zebra_shader)
        light = json.loads(mesh.materials[0][zebra_shader.LIGHT])
        assert np.allclose(light["axis"], axis) and np.allclose(light["view"], view)
        assert light["stripes"] == diagnostics.ZEBRA_STRIPES and len(mesh.materials) == 1
    normals, painted, _ = stripes[False]  # (each light has its own mesh: zebra_mesh)
    assert np.abs(diagnostics.zebra(normals, view, stripes[True][2]) - painted).max() > 0.5
    assert bpy.ops.offset_inspector.paint(diagnostic='DRAFT') == {'FINISHED'}
    assert len(mesh.materials) == 0  # no stale stripes once another diagnostic is shown


def test_refusals_leave_the_scene_unchanged(bpy, sphere):
    bpy.ops.mesh.primitive_cube_add()
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match="Cube: no exact spline data to inspect"):
        bpy.ops.offset_inspector.paint(diagnostic='CURVATURE')
    assert scene_state(bpy) == before
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == sphere)
    before = scene_state(bpy)
    with pytest.raises(RuntimeError, match="SurfSphere: not an offset result"):
        bpy.ops.offset_inspector.paint(diagnostic='OFFSET_ERROR')
    with pytest.raises(RuntimeError, match="zebra stripe direction must be a non-zero"):
        bpy.ops.offset_inspector.paint(diagnostic='ZEBRA', stripes_follow_view=False,
                                       stripe_direction=(0, 0, 0))
    assert scene_state(bpy) == before
    for obj in bpy.context.view_layer.objects:
        obj.select_set(False)
    with pytest.raises(RuntimeError, match="select the surfaces to inspect first"):
        bpy.ops.offset_inspector.paint(diagnostic='CURVATURE')
    assert scene_state(bpy) == before


def test_offset_error_of_an_elber_offset_against_its_base(bpy, sphere):
    assert bpy.ops.offset_inspector.offset(method='ELBER', distance=0.5,
                                           tolerance=1e-4) == {'FINISHED'}
    result = bpy.context.object
    assert result.name != sphere.name
    sphere.select_set(True)  # the base selected too: only the offset gets an error map
    assert bpy.ops.offset_inspector.paint(diagnostic='OFFSET_ERROR') == {'FINISHED'}
    assert f"{sphere.name} inspection" not in bpy.data.objects
    mesh = bpy.data.objects[f"{result.name} inspection"].data
    _, error = attribute(mesh, "oi_offset_error")
    from offset_inspector.bridge import nurbs_read
    bound = nurbs_read.load(result)[0].meta["certified_bound"]
    # Elber keeps the sphere's parameterisation: |A(u, v) - S(u, v) - d N(u, v)| is measured at
    # the same parameter; the offset of a (rational) sphere is a sphere, which Elber's fit
    # reproduces to rounding (its certified radial bound), plus float32 rounding
    assert np.all(np.isfinite(error)) and error.max() <= max(bound, 0.0) + 1e-6
    assert mesh["oi_diagnostic"] == "oi_offset_error" and mesh["oi_range_min"] == 0.0
    # the result's data grown about the centre by 0.01: now 0.01 from the exact offset
    # everywhere (the map is not merely zero)
    (data,) = nurbs_read.load(result)
    centre = np.array(sphere.location)
    radius = RADIUS - 0.5  # Blender's sphere has inward normals: d = 0.5 shrinks it
    data.points = centre + (data.points - centre) * (radius + 0.01) / radius
    nurbs_read.store(result, [data])
    assert bpy.ops.offset_inspector.paint(diagnostic='OFFSET_ERROR') == {'FINISHED'}
    _, error = attribute(mesh, "oi_offset_error")
    assert np.allclose(error, 0.01, atol=1e-5)
    # the scale is [0, the offset's tolerance 1e-4]: 0.01 is beyond it, in the one colour
    from offset_inspector.core.inspection import scales
    assert (mesh["oi_range_min"], mesh["oi_range_max"]) == (0.0, pytest.approx(1e-4))
    colours = attribute(mesh, "oi_color")[1]
    assert np.allclose(colours, scales.OVER_COLOR, atol=1e-6)
    assert scales.Scale.from_json(mesh["oi_scale"]).above == len(error)


def test_crease_and_gap_between_two_selected_objects(bpy, addon):
    """Two planes stored in two objects, meeting along y = 1 at 120 degrees; the second's
    offset result (shifted 0.01, its source named in meta) in a third. Painted together, each
    inspection mesh gets the crease along its own edge, zero elsewhere; the result against
    the first plane shows the gap; an object painted on its own has no join."""
    from offset_inspector.core.splines.bspline import BSplineSurface

    def plane(corner, edge_v, name, **meta):
        grid = np.array([[[0, 0], [0, 1]], [[1, 0], [1, 1]]], float)
        points = (np.asarray(corner, float) + grid[..., :1] * (1.0, 0.0, 0.0)
                  + grid[..., 1:] * np.asarray(edge_v, float))
        return BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), points, name=name,
                              meta=meta)

    a = np.radians(120.0)
    surfaces = [plane((0, 0, 0), (0, 1, 0), "flat"),
                plane((0, 1, 0), (0, np.cos(a), np.sin(a)), "bent"),
                plane((0, 1, 0.01), (0, np.cos(a), np.sin(a)), "bent.offset", method="test",
                      source=["bent"], distance=0.01)]
    objects = []
    for surface in surfaces:
        obj = bpy.data.objects.new(surface.name, bpy.data.meshes.new(surface.name))
        bpy.context.scene.collection.objects.link(obj)
        addon.bridge.nurbs_read.store(obj, [surface])
        objects.append(obj)

    def painted(diagnostic, selection):
        # a painted source is hidden behind its inspection mesh, which stands for it
        shown = [bpy.data.objects.get(f"{obj.name} inspection", obj) for obj in selection]
        addon.bridge.entity_objects.select_only(bpy.context, shown)
        assert bpy.ops.offset_inspector.paint(diagnostic=diagnostic) == {'FINISHED'}
        out = {}
        for obj in selection:
            mesh = bpy.data.objects[f"{obj.name} inspection"].data
            positions = np.array([v.co for v in mesh.vertices])
            on_edge = np.isclose(positions[:, 1], 1.0, atol=1e-6) & (positions[:, 2] < 0.005)
            name = "oi_crease_deg" if diagnostic == 'CREASE' else "oi_gap"
            out[obj.name] = (attribute(mesh, name)[1], on_edge)
        return out

    for name, (crease, on_edge) in painted('CREASE', objects[:2]).items():
        assert on_edge.sum() >= 2, name
        assert np.allclose(crease[on_edge], 120.0, atol=1e-4) and np.all(crease[~on_edge] == 0)
    gaps = painted('GAP', [objects[0], objects[2]])
    gap, on_edge = gaps["flat"]
    assert np.allclose(gap[on_edge], 0.01, atol=1e-6) and np.all(gap[~on_edge] == 0)
    gap, _ = gaps["bent.offset"]
    assert np.isclose(gap.max(), 0.01, atol=1e-6) and np.count_nonzero(gap) == on_edge.sum()
    (crease, _), = painted('CREASE', objects[:1]).values()
    assert np.all(crease == 0)


def test_loops_of_blender_s_sphere_and_torus_offsets_in_their_cusp_maps(bpy, sphere):
    """Issue 13 on Blender's own primitives: an offset result painted (CUSP) gets oi_loop, its
    vertices closer than |d| - tolerance to the base (every stored surface of the file); its
    cusp map shows them in the loop colour with a LOOP entry in the legend. Blender's sphere
    (radius 2, inward normals) offset inwards by 3 > 2 is all loop, outwards by 0.5 none; its
    torus offset into the tube past the tube radius all loop, away from it none."""
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.inspection import scales

    def painted_loops(source, distance):
        bpy.ops.object.select_all(action='DESELECT')
        source.select_set(True)
        bpy.context.view_layer.objects.active = source
        assert bpy.ops.offset_inspector.offset(method='ELBER', distance=distance,
                                               tolerance=1e-4) == {'FINISHED'}
        result = bpy.context.object
        assert bpy.ops.offset_inspector.paint(diagnostic='CUSP') == {'FINISHED'}
        mesh = bpy.data.objects[f"{result.name} inspection"].data
        kind, looped = attribute(mesh, "oi_loop")
        assert kind == ("BOOLEAN", "POINT")
        scale = scales.Scale.from_json(mesh["oi_scale"])
        assert scale.looped == int(looped.sum())
        assert f"({int(looped.sum())})" in scale.legend_texts()["loop"]
        colours = attribute(mesh, "oi_color")[1]
        shown = np.all(np.isclose(colours, scales.LOOP_COLOR, atol=1e-6), axis=1)
        assert np.array_equal(shown, looped)
        return looped, nurbs_read.load(result)[0]

    inward, _ = painted_loops(sphere, 3.0)   # inward normals: d > 0 shrinks it
    assert inward.all()
    outward, _ = painted_loops(sphere, -0.5)
    assert not outward.any()
    bpy.ops.surface.primitive_nurbs_surface_torus_add(location=(6.0, 0.0, 0.0))
    torus = bpy.context.object
    bpy.ops.offset_inspector.convert()
    (entity,) = nurbs_read.load(torus)
    (u0, u1), (v0, v1) = entity.domain
    points = entity.evaluate(np.linspace(u0, u1, 41), np.linspace(v0, v1, 41), grid=True)
    radial = np.hypot(*(points.reshape(-1, 3) - np.array(torus.location))[:, :2].T)
    minor = 0.5 * (radial.max() - radial.min())  # the tube radius
    found = [painted_loops(torus, sign * 1.4 * minor)[0] for sign in (1.0, -1.0)]
    # one side is into the tube: all of it nearer than |d| (2 r - |d|); the other none
    assert sorted((bool(f.all()), bool(f.any())) for f in found) == [(False, False),
                                                                       (True, True)]
