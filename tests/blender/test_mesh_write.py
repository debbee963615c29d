"""bridge.mesh_write in the real bpy: what is written reads back from the mesh unchanged."""
import numpy as np
import pytest

RNG = np.random.default_rng(7)


@pytest.fixture
def mesh_write(scene):
    from offset_inspector.bridge import mesh_write
    return mesh_write


def grid(rows, cols):
    """A bumpy rows x cols grid: vertices, quads, exact unit normals of z = f(x, y)."""
    x, y = np.meshgrid(np.linspace(0, 2, rows), np.linspace(0, 1, cols), indexing="ij")
    z = 0.2 * np.sin(3 * x) * np.cos(4 * y)
    dzdx, dzdy = 0.6 * np.cos(3 * x) * np.cos(4 * y), -0.8 * np.sin(3 * x) * np.sin(4 * y)
    normals = np.stack([-dzdx, -dzdy, np.ones_like(z)], axis=-1)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    index = np.arange(rows * cols).reshape(rows, cols)
    quads = np.stack([index[:-1, :-1], index[1:, :-1], index[1:, 1:], index[:-1, 1:]],
                     axis=-1).reshape(-1, 4)
    return np.stack([x, y, z], axis=-1).reshape(-1, 3), quads, normals.reshape(-1, 3)


def read(collection, prop, count, width, dtype=np.float32):
    out = np.empty(count * width, dtype=dtype)
    collection.foreach_get(prop, out)
    return out.reshape(count, width) if width > 1 else out


def corner_vertices(mesh):
    return read(mesh.loops, "vertex_index", len(mesh.loops), 1, np.int32)


def face_sizes(mesh):
    return read(mesh.polygons, "loop_total", len(mesh.polygons), 1, np.int32)


def corner_normals(mesh):
    return read(mesh.corner_normals, "vector", len(mesh.loops), 3)


def normal_tolerance():
    """How exactly this Blender keeps custom normals: 4.5 and newer as float32 vectors (the free
    `custom_normal` attribute), 4.2 encoded as two 16-bit angles in each corner's normal space
    (measured here: up to 4.3e-4 off)."""
    from offset_inspector.bridge import compat
    return 1e-6 if compat.FREE_CUSTOM_NORMALS else 1e-3


def attribute(mesh, name, prop="value", width=1, dtype=np.float32):
    attr = mesh.attributes[name]
    return read(attr.data, prop, len(attr.data), width, dtype)


@pytest.mark.parametrize("triangles", [False, True], ids=["quads", "triangles"])
def test_geometry_normals_and_attributes_read_back(mesh_write, triangles):
    vertices, faces, normals = grid(13, 9)
    if triangles:
        faces = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]])
    height = vertices[:, 2] * 10
    patch = RNG.integers(0, 5, len(faces))
    colors = RNG.random((len(vertices), 4))
    obj = mesh_write.write_mesh("grid", vertices, faces, normals,
                                point_attributes={"oi_height": height, "oi_color": colors},
                                face_attributes={"oi_patch": patch}, color=(0.2, 0.4, 0.6))
    mesh = obj.data
    assert obj.name in obj.users_scene[0].collection.objects
    assert tuple(obj.color) == pytest.approx((0.2, 0.4, 0.6, 1.0))
    np.testing.assert_allclose(read(mesh.vertices, "co", len(vertices), 3), vertices, atol=1e-6)
    np.testing.assert_array_equal(corner_vertices(mesh), faces.ravel())
    np.testing.assert_array_equal(face_sizes(mesh), faces.shape[1])
    np.testing.assert_allclose(corner_normals(mesh), normals[faces.ravel()],
                               atol=normal_tolerance())
    np.testing.assert_allclose(attribute(mesh, "oi_height"), height, rtol=1e-6)
    np.testing.assert_array_equal(attribute(mesh, "oi_patch", dtype=np.int32), patch)
    np.testing.assert_allclose(attribute(mesh, "oi_color", "color", 4), colors, rtol=1e-6)
    assert (mesh.attributes["oi_patch"].domain, mesh.attributes["oi_patch"].data_type) == (
        "FACE", "INT")
    assert (mesh.attributes["oi_color"].domain, mesh.attributes["oi_color"].data_type) == (
        "POINT", "FLOAT_COLOR")
    assert not mesh.validate(verbose=False)  # validate() returns True when it had to fix
    assert len(mesh.edges) == (12 * 9 + 8 * 13 + (12 * 8 if triangles else 0))


def test_mixed_polygons_from_flat_indices_and_sizes(mesh_write):
    vertices = np.array([(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0), (1, 1, 0), (2, 1, 0),
                         (1.5, 1.8, 0)], dtype=float)
    flat = np.array([0, 1, 4, 3, 1, 2, 5, 4, 5, 6])
    sizes = np.array([4, 3, 3])
    obj = mesh_write.write_mesh("mixed", vertices, flat, sizes=sizes)
    mesh = obj.data
    np.testing.assert_array_equal(face_sizes(mesh), sizes)
    np.testing.assert_array_equal(corner_vertices(mesh), flat)
    np.testing.assert_array_equal(read(mesh.polygons, "loop_start", 3, 1, np.int32), [0, 4, 7])
    assert not mesh.has_custom_normals


def test_replace_geometry_keeps_the_object_and_changes_the_data(mesh_write):
    vertices, faces, normals = grid(6, 5)
    obj = mesh_write.write_mesh("preview", vertices, faces, normals,
                                point_attributes={"oi_cusp": vertices[:, 0]}, color=(1, 0, 0, 1))
    moved = vertices + normals * 0.3
    same = mesh_write.replace_geometry(obj, moved, normals=-normals,
                                       point_attributes={"oi_cusp": vertices[:, 1]})
    assert same is obj and obj.data.name == "preview"
    np.testing.assert_allclose(read(obj.data.vertices, "co", len(moved), 3), moved, atol=1e-6)
    np.testing.assert_allclose(corner_normals(obj.data), -normals[faces.ravel()],
                               atol=normal_tolerance())
    np.testing.assert_allclose(attribute(obj.data, "oi_cusp"), vertices[:, 1], rtol=1e-6)

    small, small_faces, small_normals = grid(3, 3)
    mesh_write.replace_geometry(obj, small, small_faces, small_normals)
    assert (len(obj.data.vertices), len(obj.data.polygons)) == (9, 4)
    assert "oi_cusp" not in obj.data.attributes
    np.testing.assert_allclose(corner_normals(obj.data), small_normals[small_faces.ravel()],
                               atol=normal_tolerance())
    assert tuple(obj.color) == (1, 0, 0, 1)


def test_custom_normals_are_kept_where_this_blender_keeps_them(mesh_write):
    """4.5 and newer: the free FLOAT_VECTOR point attribute `custom_normal`, exact; 4.2 has no
    such attribute (one of that name would be an ordinary attribute Blender ignores): the
    encoded corner normals, rewritten by every replace_geometry (flipped normals show)."""
    import bpy
    vertices, faces, normals = grid(5, 4)
    obj = mesh_write.write_mesh("normals", vertices, faces, normals)
    mesh = obj.data
    assert mesh.has_custom_normals
    if bpy.app.version >= (4, 5, 0):
        stored = mesh.attributes[mesh_write.CUSTOM_NORMAL]
        assert (stored.domain, stored.data_type) == ("POINT", "FLOAT_VECTOR")
        np.testing.assert_array_equal(attribute(mesh, mesh_write.CUSTOM_NORMAL, "vector", 3),
                                      normals.astype(np.float32))
    else:
        assert mesh_write.CUSTOM_NORMAL not in mesh.attributes
        error = np.abs(corner_normals(mesh) - normals[faces.ravel()]).max()
        assert 1e-7 < error < 1e-3  # encoded, not exact
    for sign in (-1, 1, -1):
        mesh_write.replace_geometry(obj, vertices + sign * 0.1 * normals, normals=sign * normals)
        np.testing.assert_allclose(corner_normals(mesh), sign * normals[faces.ravel()],
                                   atol=normal_tolerance())


@pytest.mark.parametrize("kwargs, message", [
    ({"faces": np.array([[0, 1, 9]])}, "out of range"),
    ({"faces": np.array([0, 1, 2, 3]), "sizes": [3]}, "sizes"),
    ({"faces": np.array([[0, 1]])}, "k >= 3"),
    ({"normals": np.zeros((2, 3))}, "normals"),
    ({"point_attributes": {"a": np.zeros(3)}}, "3 values for 4"),
    ({"point_attributes": {"a": np.array(["x"] * 4)}}, "cannot store"),
])
def test_bad_input_is_refused_before_anything_is_created(mesh_write, kwargs, message):
    import bpy
    args = {"faces": np.array([[0, 1, 2, 3]]), **kwargs}
    vertices = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], dtype=float)
    before = len(bpy.data.objects), len(bpy.data.meshes)
    with pytest.raises(ValueError, match=message):
        mesh_write.write_mesh("bad", vertices, **args)
    assert (len(bpy.data.objects), len(bpy.data.meshes)) == before


def test_set_active_color_makes_the_attribute_the_displayed_one(mesh_write):
    vertices, faces, _ = grid(4, 4)
    colors = {"oi_a": RNG.random((16, 4)), "oi_b": RNG.random((16, 4))}
    obj = mesh_write.write_mesh("painted", vertices, faces, point_attributes=colors)
    for name in ("oi_b", "oi_a", "oi_b"):
        mesh_write.set_active_color(obj.data, name)
        colours = obj.data.color_attributes
        assert colours.active_color_name == name
        assert colours[colours.render_color_index].name == name
