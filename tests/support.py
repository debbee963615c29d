"""Random splines for the property tests (one generator, shared by the test modules)."""
import pathlib
import subprocess
import sys

import numpy as np

from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface, TensorSpline


def random_knots(rng, p, n, clamped=True):
    """Knots of n points on the domain [0, 1]: interior knots repeated up to p times; ends
    clamped, or outer knots outside [0, 1] (sometimes partly at the ends)."""
    inner, left = [], n - p - 1
    while left > 0:
        mult = min(int(rng.integers(1, p + 1)), left)
        inner += [rng.uniform(0.02, 0.98)] * mult
        left -= mult
    if clamped:
        outer_left, outer_right = np.zeros(p), np.ones(p)
    else:
        outer_left = np.where(rng.random(p) < 0.3, 0.0, rng.uniform(-1, 0, p))
        outer_right = np.where(rng.random(p) < 0.3, 1.0, rng.uniform(1, 2, p))
    return np.sort(np.r_[outer_left, 0.0, inner, 1.0, outer_right])


def random_curve(rng, degree, rational, clamped=True, dim=None):
    n = degree + 1 + int(rng.integers(0, 6))
    dim = dim or int(rng.integers(1, 5))
    weights = rng.uniform(0.3, 3.0, n) if rational else None
    return BSplineCurve(degree, random_knots(rng, degree, n, clamped),
                        rng.normal(size=(n, dim)) * 10 ** rng.uniform(-2, 2), weights)


def random_surface(rng, degrees, rational, clamped=True, extra=4, dim=3):
    """Random points (normal distribution), up to `extra` points beyond degree + 1 a side: a
    BSplineSurface, or with dim != 3 a TensorSpline of dim-D points."""
    shape = [p + 1 + int(rng.integers(0, extra)) for p in degrees]
    knots = [random_knots(rng, p, n, clamped) for p, n in zip(degrees, shape)]
    weights = rng.uniform(0.3, 3.0, shape) if rational else None
    kind = BSplineSurface if dim == 3 else TensorSpline
    return kind(degrees, knots, rng.normal(size=shape + [dim]), weights)


def assert_derivatives_match_finite_differences(spline, u, v, h=1e-6):
    """A tensor spline's first and second derivatives at (u, v) against central differences
    of its own lower derivatives (points away from the knots, where a derivative may jump)."""
    d = spline.derivatives(u, v, 2)
    du = (spline.derivatives(u + h, v, 1) - spline.derivatives(u - h, v, 1)) / (2 * h)
    dv = (spline.derivatives(u, v + h, 1) - spline.derivatives(u, v - h, 1)) / (2 * h)
    scale = 1 + np.abs(d).max()
    assert np.allclose(du[0, 0], d[1, 0], atol=1e-5 * scale)
    assert np.allclose(dv[0, 0], d[0, 1], atol=1e-5 * scale)
    assert np.allclose(du[1, 0], d[2, 0], atol=1e-4 * scale)
    assert np.allclose(dv[1, 0], d[1, 1], atol=1e-4 * scale)
    assert np.allclose(dv[0, 1], d[0, 2], atol=1e-4 * scale)


def planar_cross(a, b):
    """The z component of a x b for vectors in the plane (..., 2): twice the signed area of
    their triangle (numpy 2 deprecates np.cross of 2-D vectors)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def blender_sphere(radius=2.0):
    """The NURBS sphere of Blender's primitive_nurbs_surface_sphere_add(radius), as
    nurbs_read reads it (without Blender's float32 rounding): degree 2, 5 x 10 points, poles
    at u = 0 (z = -r) and u = 2, the ring closed by wrapping (v runs 0..5 of knots 0..6),
    a_u x a_v pointing inwards. For engine tests that need Blender's own parameterisation
    (tests/blender checks it against the real one)."""
    ring = np.array([[-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0], [1, 1], [0, 1], [-1, 1],
                     [-1, 0], [-1, -1]], dtype=float)
    ring_w = np.where(np.arange(10) % 2, np.sqrt(0.5), 1.0)
    heights = np.array([-1, -1, 0, 1, 1], dtype=float)
    scale = np.array([0, 1, 1, 1, 0], dtype=float)
    points = np.zeros((5, 10, 3))
    points[..., :2] = radius * scale[:, None, None] * ring[None]
    points[..., 2] = radius * heights[:, None]
    weights = np.where(np.arange(5)[:, None] % 2, np.sqrt(0.5), 1.0) * ring_w[None]
    knots_u = [0, 0, 0, 1, 1, 2, 2, 2]
    knots_v = [0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]
    return BSplineSurface((2, 2), (knots_u, knots_v), points, weights, name="SurfSphere")


def blender_torus(major=0.75, minor=0.25):
    """The NURBS torus of Blender's primitive_nurbs_surface_torus_add (major 0.75, minor
    0.25 as Blender 5.0 makes it), without the float32 rounding: the square circle (weights
    1, sqrt(1/2), cyclic, the first two points repeated) from (0, -1) as the tube's profile
    about the radius `major`, revolved by the same circle; knots 0 1 1 2 2 ... 6 6 both ways,
    two seams."""
    ring = np.array([[-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0], [1, 1], [0, 1], [-1, 1],
                     [-1, 0], [-1, -1]], dtype=float)
    ring_w = np.where(np.arange(10) % 2, np.sqrt(0.5), 1.0)
    tube = ring[[2, 3, 4, 5, 6, 7, 8, 1, 2, 3]]
    points = np.zeros((10, 10, 3))
    points[..., :2] = (major + minor * tube[:, 0])[:, None, None] * ring[None]
    points[..., 2] = minor * tube[:, 1][:, None]
    knots = [0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6]
    return BSplineSurface((2, 2), (knots, knots), points, np.outer(ring_w, ring_w),
                          name="SurfTorus")


def world_vertices(obj, depsgraph=None):
    """Blender's own tessellation of an object, in world space (needs bpy)."""
    import bpy
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    co = np.zeros(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    evaluated.to_mesh_clear()
    matrix = np.array(obj.matrix_world)
    return co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]


def set_points(spline, values, field="co"):
    """Every point of a NURBS spline at once (bridge.nurbs_write.set_points: foreach_set, then
    the update tag Blender 4.2 needs; needs bpy)."""
    from offset_inspector.bridge import nurbs_write
    nurbs_write.set_points(spline, values, field)


def converted(bpy, primitive, radii=None):
    """A Blender NURBS primitive ("surface", "sphere", "torus", ...) added, its points' radii
    set from radii(count) when given, and converted: the object (needs bpy)."""
    getattr(bpy.ops.surface, f"primitive_nurbs_surface_{primitive}_add")()
    obj = bpy.context.object
    if radii is not None:
        spline = obj.data.splines[0]
        set_points(spline, radii(len(spline.points)), "radius")
    assert bpy.ops.offset_inspector.convert() == {'FINISHED'}
    return obj


def mesh_coordinates(obj):
    """The vertex coordinates of a mesh object's own data: (n, 3) (needs bpy)."""
    co = np.zeros(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def offset_bottle(bpy, path, method, distance, tolerance):
    """The bottle written to JSON at `path`, imported and offset by the operator (needs bpy):
    (sources, their stored data, the new objects, their entities), checking on the way that the
    import gives two surfaces and the offset two new meshes holding Body.offset, Shoulder.offset."""
    from offset_inspector.bridge import nurbs_read
    from offset_inspector.core.formats import exchange
    from offset_inspector.core.models import models

    exchange.write(path, models.bottle())
    assert bpy.ops.offset_inspector.import_json(filepath=str(path)) == {'FINISHED'}
    sources = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    assert [o.type for o in sources] == ["SURFACE", "SURFACE"]
    stored = [o[nurbs_read.PROPERTY] for o in sources]

    assert bpy.ops.offset_inspector.offset(method=method, distance=distance,
                                           tolerance=tolerance) == {'FINISHED'}
    results = sorted(bpy.context.selected_objects, key=lambda o: o.name)
    assert len(results) == 2 and not set(results) & set(sources)
    assert all(o.type == 'MESH' and len(o.data.vertices) > 0 for o in results)
    offsets = [e for o in results for e in nurbs_read.load(o)]
    assert sorted(e.name for e in offsets) == ["Body.offset", "Shoulder.offset"]
    return sources, stored, results, offsets


def last_result(bpy):
    """(operator label, {result name: {figure: value}}) of the scene's last result, as the last
    operator kept it (bridge.last_result.keep_result; needs bpy)."""
    import json
    kept = json.loads(bpy.context.scene.offset_inspector.last_result)
    return kept["operator"], {result["name"]: result["figures"] for result in kept["results"]}


def png_pixels(path):
    """(height, width, 4) floats of a PNG, top row first (Blender's image loader; needs bpy)."""
    import bpy
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1]


REPO = pathlib.Path(__file__).resolve().parents[1]


def run_command(*args, cwd=None, env=None, timeout=240):
    """`python <repo> ARGS...` in a fresh process (the batch command as users run it)."""
    return subprocess.run([sys.executable, str(REPO), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd, env=env)


LIMITED = """
import resource, signal, subprocess, sys
which, limit, timeout, args = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4:]
def limited():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write beyond RLIMIT_FSIZE: EFBIG, no kill
    resource.setrlimit(getattr(resource, which), (limit, limit))
result = subprocess.run([sys.executable, *args], preexec_fn=limited, capture_output=True,
                        text=True, timeout=timeout)
sys.stdout.write(result.stdout)
sys.stderr.write(result.stderr)
sys.exit(result.returncode)
"""


def run_limited(which, limit, *args, timeout=180):
    """run_command's process under the resource limit `which` ("RLIMIT_FSIZE": bytes a file
    may grow to; "RLIMIT_AS": bytes of address space) set in between, so that only the batch
    command is limited, not the interpreter that starts it."""
    return subprocess.run([sys.executable, "-c", LIMITED, which, str(limit), str(timeout),
                           str(REPO), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout + 60)


def assert_refused(result, *pieces):
    """Exit 2 with exactly one stderr line "offset_inspector: ..." holding every piece."""
    lines = result.stderr.splitlines()
    assert result.returncode == 2, result.stderr
    assert len(lines) == 1 and lines[0].startswith("offset_inspector: "), result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert all(p in lines[0] for p in pieces), lines[0]


def add_3dm_object(model, geometry, name):
    """Add geometry to a rhino3dm File3dm under an object name."""
    import rhino3dm
    attributes = rhino3dm.ObjectAttributes()
    attributes.Name = name
    model.Objects.Add(geometry, attributes)


def bpt_text(patches):
    """The .bpt text of Bezier patches (core.formats.bpt's layout: per patch "m n", then the
    points row by row, a row holding point i of every u for one v)."""
    lines = [str(len(patches))]
    for patch in patches:
        m, n = patch.degree
        lines.append(f"{m} {n}")
        rows = np.asarray(patch.points).transpose(1, 0, 2).reshape(-1, 3)
        lines += [" ".join(repr(float(c)) for c in point) for point in rows]
    return "\n".join(lines) + "\n"


def assert_same_spline(written, read, relative=1e-12, end_knots=True):
    """A spline read back from a file equals the one written: control points (relative to
    their largest coordinate), weights (None read as all 1) and knots (relative to the knots'
    range; end_knots=False leaves out the first and last of each vector, which Rhino's
    OpenNURBS does not store) to `relative`, the degrees equal."""
    assert np.all(np.atleast_1d(written.degree) == np.atleast_1d(read.degree))
    assert read.points.shape == written.points.shape
    scale = max(float(np.abs(written.points).max()), 1e-300)
    assert np.abs(read.points - written.points).max() <= relative * scale
    ones = np.ones(written.points.shape[:-1])
    w0 = ones if written.weights is None else written.weights
    w1 = ones if read.weights is None else read.weights
    assert np.abs(w1 - w0).max() <= relative * np.abs(w0).max()
    pairs = zip(*(k if isinstance(k, tuple) else (k,) for k in (written.knots, read.knots)))
    for k0, k1 in pairs:
        assert len(k0) == len(k1)
        keep = slice(None) if end_knots else slice(1, -1)
        assert np.abs(k1[keep] - k0[keep]).max() <= relative * np.ptp(k0)


def assert_same_trims(written, read, relative=1e-12):
    """The trimming loops read back equal those written (loop by loop, curve by curve)."""
    loops0, loops1 = getattr(written, "trims", None) or [], getattr(read, "trims", None) or []
    assert len(loops1) == len(loops0)
    for loop0, loop1 in zip(loops0, loops1):
        assert len(loop1) == len(loop0)
        for c0, c1 in zip(loop0, loop1):
            assert_same_spline(c0, c1, relative)


def occ_read_faces(path, reader_class):
    """(faces, valid) of a CAD file as OpenCASCADE's reader (IGESControl_Reader or
    STEPControl_Reader: needs OCP, the bench requirements) transfers it: the number of faces
    of its shape and whether BRepCheck finds it valid."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    reader = reader_class()
    assert reader.ReadFile(str(path)) == IFSelect_RetDone
    reader.TransferRoots()
    shape = reader.OneShape()
    explorer, faces = TopExp_Explorer(shape, TopAbs_FACE), 0
    while explorer.More():
        faces += 1
        explorer.Next()
    return faces, BRepCheck_Analyzer(shape).IsValid()


# ---------------------------------------------------------------- shapes whose offsets loop

def flat_patch(x0, x1, z, facing_up, name):
    """A flat B-spline patch: the rectangle [x0, x1] x [0, 1] at height z, its normal S_u x S_v
    up or down."""
    ys = [0.0, 1.0] if facing_up else [1.0, 0.0]
    points = [[[x, y, z] for y in ys] for x in (x0, x1)]
    return BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), points, name=name)


def wavy_sheet(crests, amplitude, length=1.0):
    """A cubic B-spline sheet z ~ amplitude sin(2 pi crests x / length) over [0, length] x
    [0, 0.3] (control points of the sine at the Greville abscissae), normal S_u x S_v up."""
    count = 12 * crests + 4
    knots = np.concatenate([[0] * 3, np.linspace(0, 1, count - 2), [1] * 3])
    greville = np.array([knots[i + 1:i + 4].mean() for i in range(count)])
    x = length * greville
    z = amplitude * np.sin(2 * np.pi * crests * x / length)
    points = np.zeros((count, 2, 3))
    points[:, :, 0], points[:, :, 2] = x[:, None], z[:, None]
    points[:, 1, 1] = 0.3
    return BSplineSurface((3, 1), (knots, [0, 0, 1, 1]), points, name="wavy")
