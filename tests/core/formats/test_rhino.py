"""Rhino .3dm files read by core.formats.rhino, on files written by rhino3dm (OpenNURBS) itself:
the numbers read equal those rhino3dm was given (1e-12 relative), surfaces and curves evaluate
as rhino3dm evaluates them, faces' normals point out of closed Breps (reversed faces
included), plane faces' trims lie on their edges (caps whose loops cross skipped with the
reason), and the teapot goes through .3dm unchanged."""
import numpy as np
import pytest
import rhino3dm as r

from offset_inspector.core.formats import bpt, exchange
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import rhino, trims

from ...conftest import TEAPOT
from ...support import add_3dm_object


def nurbs_surface(degree, knots, points, weights=None):
    """A rhino3dm NurbsSurface from complete knot vectors and Euclidean points."""
    nu, nv = points.shape[:2]
    s = r.NurbsSurface.Create(3, weights is not None, degree[0] + 1, degree[1] + 1, nu, nv)
    for axis, k in enumerate(knots):
        target = s.KnotsU if axis == 0 else s.KnotsV
        for i, value in enumerate(k[1:-1]):  # OpenNURBS drops the two end knots
            target[i] = float(value)
    w = np.ones((nu, nv)) if weights is None else weights
    for i in range(nu):
        for j in range(nv):
            x, y, z = points[i, j] * w[i, j]
            s.Points[i, j] = r.Point4d(x, y, z, w[i, j])
    assert s.IsValid
    return s


def rational_patch():
    rng = np.random.default_rng(12)
    u, v = np.meshgrid(np.linspace(0, 3, 5), np.linspace(0, 2, 4), indexing="ij")
    points = (np.stack([u, v, np.sin(u) * np.cos(v)], axis=-1)
              + 0.05 * rng.standard_normal((5, 4, 3)))
    weights = 0.5 + rng.random((5, 4))
    knots = ([0, 0, 0, 0.4, 1.1, 2, 2, 2], [-1, -1, -1, 0.5, 3, 3, 3])
    return (2, 2), knots, points, weights


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("rhino") / "model.3dm"
    model = r.File3dm()
    model.Settings.ModelUnitSystem = r.UnitSystem.Millimeters
    sphere = r.Sphere(r.Point3d(1, 2, 3), 2.0)
    add_3dm_object(model, sphere.ToNurbsSurface(), "sphere")
    add_3dm_object(model, nurbs_surface(*rational_patch()), "patch")
    add_3dm_object(model, r.Brep.CreateFromBox(r.Box(r.BoundingBox(0, 0, 0, 1, 2, 3))), "box")
    circle = r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0.5, 0.5, 0), 0.25))
    add_3dm_object(model, r.Brep.CreateTrimmedPlane(r.Plane.WorldXY(), circle), "disc")
    # rhino3dm 8.35 places an Extrusion's inner profile away from where it is given: (0, 2.3)
    # lands inside the outer circle, (0.3, 0) across it (caps with crossing loops: skipped)
    for name, centre in (("tube", (0, 2.3, 0)), ("crossed", (0.3, 0, 0))):
        tube = r.Extrusion.Create(
            r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0, 0, 0), 2.0)), 3.0, True)
        assert tube.AddInnerProfile(r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(*centre),
                                                                           0.5)))
        add_3dm_object(model, tube, name)
    flipped = r.Brep.CreateFromBox(r.Box(r.BoundingBox(0, 0, 0, 1, 2, 3)))
    flipped.Flip()
    add_3dm_object(model, flipped, "flipped")
    add_3dm_object(model, circle, "circle")
    model.Objects.AddPoint(r.Point3d(1, 1, 1))
    assert model.Write(str(path), 8)
    entities, report = rhino.read(path)
    return path, {e.name: e for e in entities}, report, r.File3dm.Read(str(path))


def objects(model):
    return {model.Objects[i].Attributes.Name: model.Objects[i].Geometry
            for i in range(len(model.Objects))}


def test_what_is_read_and_reported(written):
    _, entities, report, _ = written
    assert report == ["skipped 2 x Brep face: trimming loop 0 (outer) crosses or touches "
                      "trimming loop 1 (hole)", "skipped 1 x Point: not geometry the engine reads"]
    assert sorted(entities) == sorted(
        ["sphere", "patch", "disc.face0", "circle"] + [f"box.face{k}" for k in range(6)]
        + [f"flipped.face{k}" for k in range(6)] + [f"tube.face{k}" for k in range(4)]
        + ["crossed.face0", "crossed.face1"])  # its walls; its caps cross
    meta = entities["sphere"].meta
    assert (meta["units"], meta["unit_scale"], meta["source_format"]) == ("mm", 1e-3, "3dm")


def test_numbers_are_the_ones_written(written):
    _, entities, _, _ = written
    degree, knots, points, weights = rational_patch()
    patch = entities["patch"]
    assert patch.degree == degree
    for a, b in zip(patch.knots, knots):
        assert np.array_equal(a, b)
    assert np.allclose(patch.weights, weights, rtol=1e-15, atol=0)
    assert np.allclose(patch.points, points, rtol=1e-12, atol=1e-12 * np.abs(points).max())


def test_surfaces_and_curves_evaluate_as_rhino3dm_does(written):
    _, entities, _, model = written
    geometry = objects(model)
    for name in ("sphere", "patch"):
        surface, theirs = entities[name], geometry[name]
        (u0, u1), (v0, v1) = surface.domain
        u, v = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, 9), np.linspace(v0, v1, 7)))
        ours = surface.evaluate(u, v)
        expected = np.array([[p.X, p.Y, p.Z] for p in map(theirs.PointAt, u, v)])
        assert np.allclose(ours, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    sphere = entities["sphere"]
    u, v = np.meshgrid(np.linspace(*sphere.domain[0], 40), np.linspace(*sphere.domain[1], 30))
    radius = np.linalg.norm(sphere.evaluate(u.ravel(), v.ravel()) - [1, 2, 3], axis=1)
    assert np.allclose(radius, 2.0, rtol=1e-14)
    curve, theirs = entities["circle"], geometry["circle"]
    t = np.linspace(*curve.domain, 33)
    expected = np.array([[p.X, p.Y, p.Z] for p in map(theirs.PointAt, t)])
    assert np.allclose(curve.evaluate(t), expected, rtol=0, atol=1e-14)


def outward(surface, center):
    """Whether S_u x S_v points away from `center` all over the surface (a convex solid)."""
    (u0, u1), (v0, v1) = surface.domain
    u, v = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, 5)[1:-1],
                                            np.linspace(v0, v1, 5)[1:-1]))
    normals, _, _ = surface.normals(u, v)
    return np.all(np.einsum("ij,ij->i", normals, surface.evaluate(u, v) - center) > 0)


def test_face_normals_point_out_of_closed_breps_reversed_faces_too(written):
    _, entities, _, _ = written
    center = np.array([0.5, 1.0, 1.5])
    assert all(outward(entities[f"box.face{k}"], center) for k in range(6))
    # Flip() reverses every face: read with u and v swapped, S_u x S_v now points inwards
    for k in range(6):
        face = entities[f"flipped.face{k}"]
        assert "OrientationIsReversed" in face.meta["orientation"]
        assert not outward(face, center)
        assert outward(swapped(face), center)


def swapped(surface):
    return BSplineSurface(surface.degree[::-1], surface.knots[::-1],
                          surface.points.transpose(1, 0, 2), surface.weights, surface.name)


def test_plane_trims_lie_on_their_edges_exactly(written):
    _, entities, _, _ = written
    disc = entities["disc.face0"]
    (loop,) = disc.trims
    p = trims.loop_polygon(loop)
    on_surface = disc.evaluate(p[:, 0], p[:, 1])
    assert np.allclose(np.linalg.norm(on_surface - [0.5, 0.5, 0], axis=1), 0.25, rtol=1e-13)
    assert trims.signed_area(loop) > 0 and disc.meta["trim_gap"] < 1e-14
    # the tube's caps: an outer circle of radius 2 and a hole of radius 0.5 (its profile is
    # placed in the profile plane's coordinates): on the Brep's edges as rhino3dm evaluates them
    brep = objects(written[3])["tube"].ToBrep(False)
    edges = np.concatenate([[[q.X, q.Y, q.Z] for q in map(e.PointAt, np.linspace(
        e.Domain.T0, e.Domain.T1, 2001))] for e in brep.Edges])
    caps = [entities[f"tube.face{k}"] for k in range(4) if getattr(entities[f"tube.face{k}"],
                                                                  "trims", None)]
    assert len(caps) == 2
    for cap in caps:
        outer, hole = cap.trims
        assert trims.signed_area(outer) > 0 > trims.signed_area(hole)
        for loop, radius in ((outer, 2.0), (hole, 0.5)):
            p = trims.loop_polygon(loop)
            xyz = cap.evaluate(p[:, 0], p[:, 1])
            center = (xyz.max(axis=0) + xyz.min(axis=0)) / 2
            assert np.allclose(np.linalg.norm(xyz - center, axis=1), radius, rtol=1e-12)
            nearest = np.linalg.norm(xyz[:, None] - edges[None], axis=2).min(axis=1)
            assert nearest.max() < 2e-3 * radius  # (the edges sampled at 2001 points each)
    # walls and caps together bound the solid: their normals point out of it
    bottom, top = sorted(caps, key=lambda c: c.evaluate([c.domain[0][0]], [c.domain[1][0]])[0, 2])
    assert bottom.normals(*[[np.mean(d)] for d in bottom.domain])[0][0, 2] == pytest.approx(-1)
    assert top.normals(*[[np.mean(d)] for d in top.domain])[0][0, 2] == pytest.approx(1)


def test_trims_survive_the_exchange_format_exactly(written, tmp_path):
    _, entities, _, _ = written
    faces = [e for e in entities.values() if getattr(e, "trims", None)]
    path = tmp_path / "faces.json"
    exchange.write(path, faces)
    back = exchange.read(path)
    assert exchange.dumps(back) == path.read_text(encoding="utf-8")
    assert [len(b.trims) for b in back] == [len(a.trims) for a in faces]


def test_teapot_through_3dm_is_unchanged(tmp_path):
    patches = bpt.read(TEAPOT)
    model = r.File3dm()
    for patch in patches:
        add_3dm_object(model, nurbs_surface(patch.degree, patch.knots, patch.points), patch.name)
    path = tmp_path / "teapot.3dm"
    assert model.Write(str(path), 8)
    back, report = rhino.read(path)
    assert report == [] and len(back) == 32
    for a, b in zip(patches, back, strict=True):
        assert b.name == a.name and b.degree == a.degree and b.weights is None
        assert np.array_equal(a.points, b.points)
        assert all(np.array_equal(x, y) for x, y in zip(a.knots, b.knots))


def test_bad_files_are_one_clear_error(written, tmp_path):
    data = written[0].read_bytes()
    cut = tmp_path / "cut.3dm"
    cut.write_bytes(data[:len(data) // 2])
    with pytest.raises(InputError, match=r"cut\.3dm: a truncated or corrupted \.3dm file"):
        rhino.read(cut)
    bad = bytearray(data)
    weight = np.float64(rational_patch()[3][0, 0]).tobytes()  # a weight of the patch, changed
    at = data.find(weight)
    assert at > 0
    bad[at:at + 8] = np.float64(7.0).tobytes()
    (tmp_path / "bad.3dm").write_bytes(bytes(bad))
    with pytest.raises(InputError, match=r"bad\.3dm: a truncated or corrupted \.3dm file"):
        rhino.read(tmp_path / "bad.3dm")
    (tmp_path / "text.3dm").write_text("solid cube\n")
    with pytest.raises(InputError, match=r"text\.3dm: not a Rhino \.3dm file"):
        rhino.read(tmp_path / "text.3dm")
    with pytest.raises(InputError, match=r"missing\.3dm: cannot read"):
        rhino.read(tmp_path / "missing.3dm")
