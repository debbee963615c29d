"""Analytic STEP faces (core.formats.step_analytic) on a file OpenCASCADE wrote,
tests/data/analytic_occ.stp (test_step_analytic_occ.write_analytic_file; read here on every
machine): a 40 x 30 x 20 box with a hole of radius 6 through it, a cone frustum (radii 8 and 3,
height 12), a sphere of radius 7, a torus (radii 10 and 3), a cone to its apex, a spherical cap
to its pole and a sector of a cylinder. Every face is read as an exact rational NURBS, none
skipped; their trimmed areas are the exact formulas' within 1e-9; their points lie on the exact
surfaces and their normals S_u x S_v point out of the solids (the faces' same_sense); the
hole's trim on the box's top face lies on the hole's edge; the same file in degrees reads the
same; a face the reader cannot bound is skipped with its reason."""
import re

import numpy as np
import pytest

from offset_inspector.core.formats import step, step_analytic, trims
from offset_inspector.core.splines.bspline import bounding_box_diagonal

from ...conftest import ROOT
from .test_step_file import trimmed_area

ANALYTIC_STEP = ROOT / "tests" / "data" / "analytic_occ.stp"
HOLE_AXIS, HOLE_RADIUS = np.array([20.0, 15.0]), 6.0
CAP_LATITUDE, SECTOR = 0.5, 3.0  # the cap's lower latitude, the sector's angle
# the solids: a point inside each (for the planes' outward normals: all are convex but the
# box's hole, checked apart), and its curved faces' geometry
INSIDE = {"box": (20.0, 15.0, 10.0), "frustum": (70.0, 0.0, 6.0), "sphere": (0.0, 70.0, 0.0),
          "torus": (80.0, 70.0, 0.0), "apex cone": (140.0, 0.0, 2.0),
          "cap": (140.0, 70.0, 4.0),
          "sector": (1.5 * np.cos(1.5), 140 + 1.5 * np.sin(1.5), 2.5)}
SPHERES = {"sphere": ((0.0, 70.0, 0.0), 7.0), "cap": ((140.0, 70.0, 0.0), 5.0)}
CONES = {"frustum": ((70.0, 0.0), 8.0, 5.0 / 12.0), "apex cone": ((140.0, 0.0), 4.0, 4.0 / 6.0)}
TORUS_CENTRE = np.array([70.0, 70.0, 0.0])
SECTOR_AXIS = np.array([0.0, 140.0])
EXACT_AREAS = sorted(
    [1200 - 36 * np.pi] * 2 + [40 * 20.0] * 2 + [30 * 20.0] * 2 + [2 * np.pi * 6 * 20]
    + [np.pi * (8 + 3) * 13, np.pi * 9, np.pi * 64]  # the frustum: side (slant 13), discs
    + [4 * np.pi * 49, 4 * np.pi ** 2 * 10 * 3]
    + [np.pi * 4 * np.sqrt(4 ** 2 + 6 ** 2), np.pi * 16]  # the apex cone
    + [2 * np.pi * 25 * (1 - np.sin(CAP_LATITUDE)), np.pi * (5 * np.cos(CAP_LATITUDE)) ** 2]
    + [SECTOR * 3 * 5, 0.5 * 9 * SECTOR, 0.5 * 9 * SECTOR, 3 * 5.0, 3 * 5.0])


def area(surface):
    return trimmed_area(surface) if getattr(surface, "trims", None) else \
        trimmed_area(surface, untrimmed=True)


def kind(surface):
    return surface.meta["converted_from"].split(":")[0]


@pytest.fixture(scope="module")
def analytic():
    return step.read(ANALYTIC_STEP)


def test_every_face_is_read_with_the_exact_areas(analytic):
    entities, report = analytic
    assert b"Open CASCADE STEP processor" in ANALYTIC_STEP.read_bytes()[:400]
    assert report == [] and len(entities) == len(EXACT_AREAS) == 21
    kinds = sorted(kind(e) for e in entities)
    assert kinds == ["CONICAL_SURFACE"] * 2 + ["CYLINDRICAL_SURFACE"] * 2 + ["PLANE"] * 14 + [
        "SPHERICAL_SURFACE"] * 2 + ["TOROIDAL_SURFACE"]
    assert all(e.rational for e in entities if kind(e) != "PLANE")
    assert np.allclose(sorted(area(e) for e in entities), EXACT_AREAS, rtol=1e-9, atol=0)
    # the box's top and bottom: an outer rectangle and the hole; no other face has a hole,
    # and the curved faces' bounds are their NURBS's boundary (natural bounds)
    loops = [len(getattr(e, "trims", None) or []) for e in entities]
    assert sorted(loops)[-2:] == [2, 2] and max(sorted(loops)[:-2]) == 1
    assert all(not getattr(e, "trims", None) for e in entities if kind(e) != "PLANE")
    assert all(e.meta["units"] == "mm" for e in entities)


def samples(surface, count=41):
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.meshgrid(np.linspace(u0, u1, count), np.linspace(v0, v1, count), indexing="ij")
    u, v = u.ravel(), v.ravel()
    normals, degenerate, _ = surface.normals(u, v)
    return surface.evaluate(u, v), normals, degenerate


def test_points_lie_on_the_exact_surfaces_and_normals_point_out(analytic):
    check_points_and_normals(analytic[0])


def check_points_and_normals(entities):
    """Every face of the solids of analytic_occ.stp: sampled points on its exact surface, the
    normals S_u x S_v out of its solid."""
    size = 100.0
    for surface in entities:
        points, normals, degenerate = samples(surface)
        name = kind(surface)
        solid = min(INSIDE, key=lambda k: np.linalg.norm(points.mean(axis=0) - INSIDE[k]))
        if name == "SPHERICAL_SURFACE":
            centre, radius = SPHERES[solid]
            radial = points - centre
            assert np.abs(np.linalg.norm(radial, axis=1) - radius).max() <= 1e-12 * size
            # undefined only at the poles
            assert np.allclose(np.abs(points[degenerate, 2]), radius, atol=1e-12)
            assert np.allclose(normals[~degenerate], radial[~degenerate] / radius, atol=1e-9)
            continue
        if name == "CONICAL_SURFACE":  # the apex: a pole of the NURBS
            axis, bottom, slope = CONES[solid]
            radial = points[:, :2] - axis
            across = np.linalg.norm(radial, axis=1)
            # radius bottom - slope z (the frustum's semi-angle to the file's 10 digits)
            assert np.abs(across - (bottom - points[:, 2] * slope)).max() <= 1e-9 * size
            regular = across > 1e-9
            assert np.allclose(across[degenerate], 0.0, atol=1e-9)
            exact = np.c_[radial[regular] / across[regular, None], np.full(regular.sum(), slope)]
            assert np.allclose(normals[regular & ~degenerate],
                               (exact / np.linalg.norm(exact, axis=1)[:, None])[
                                   ~degenerate[regular]], atol=1e-9)
            continue
        assert not degenerate.any()
        if name == "TOROIDAL_SURFACE":
            relative = points - TORUS_CENTRE
            across = np.hypot(relative[:, 0], relative[:, 1])
            assert np.abs(np.hypot(across - 10.0, relative[:, 2]) - 3.0).max() <= 1e-12 * size
            core = TORUS_CENTRE + 10.0 * np.c_[relative[:, :2] / across[:, None],
                                               np.zeros(len(points))]
            assert np.allclose(normals, (points - core) / 3.0, atol=1e-9)
        elif name == "CYLINDRICAL_SURFACE":
            axis, radius, inwards = (HOLE_AXIS, HOLE_RADIUS, True) if solid == "box" else \
                (SECTOR_AXIS, 3.0, False)
            radial = points[:, :2] - axis
            assert np.abs(np.linalg.norm(radial, axis=1) - radius).max() <= 1e-12 * size
            # the hole's outward normal (out of the solid) points to its axis
            assert np.allclose(normals[:, :2], (-1 if inwards else 1) * radial / radius,
                               atol=1e-12)
            assert np.allclose(normals[:, 2], 0.0, atol=1e-12)
        else:  # planes: faces of convex solids (the box's too: the hole is not a plane)
            assert np.abs(np.ptp(points @ normals[0])) <= 1e-12 * size  # flat
            assert np.all(np.einsum("ij,ij->i", normals, points - INSIDE[solid]) > 0)


def test_the_hole_s_trim_lies_on_its_edge(analytic):
    entities, _ = analytic
    top = [e for e in entities if kind(e) == "PLANE" and getattr(e, "trims", None)
           and len(e.trims) == 2 and e.evaluate([e.domain[0][0]], [e.domain[1][0]])[0, 2] == 20]
    (top,) = top
    outer, hole = top.trims
    assert [c.degree for c in outer] == [1] * 4 and [c.degree for c in hole] == [2]
    t = np.linspace(*hole[0].domain, 200)
    points = top.evaluate(*hole[0].evaluate(t).T)
    assert np.allclose(np.linalg.norm(points[:, :2] - HOLE_AXIS, axis=1), HOLE_RADIUS,
                       rtol=0, atol=1e-12)
    assert np.allclose(points[:, 2], 20.0, rtol=0, atol=1e-12)


def in_degrees(text):
    """The file with every PLANE_ANGLE_UNIT made degrees (a CONVERSION_BASED_UNIT), the angle
    coordinates of the pcurves on the curved surfaces (LINE origins, B-spline control points:
    u, and v on spheres and tori) and the cones' semi-angles written in degrees."""
    instances = step.parse(text)
    angles = {n: (True, "SPHERICAL_SURFACE" in parts or "TOROIDAL_SURFACE" in parts)
              for n, parts in instances.items() if step_analytic.converts(parts)
              and "PLANE" not in parts}
    converted = {}  # CARTESIAN_POINT id -> which of its coordinates are angles
    for parts in instances.values():
        if "PCURVE" in parts and parts["PCURVE"][1] in angles:
            representation = instances[parts["PCURVE"][2]]["DEFINITIONAL_REPRESENTATION"]
            for item in (instances[r] for r in representation[1]):
                refs = [item["LINE"][1]] if "LINE" in item else \
                    item.get("B_SPLINE_CURVE_WITH_KNOTS", [None, None, []])[2]
                converted.update({int(r): angles[parts["PCURVE"][1]] for r in refs})

    def point(match):
        number, values = int(match.group(1)), [float(x) for x in match.group(2).split(",")]
        if number in converted:
            values = [np.degrees(x) if angle else x
                      for x, angle in zip(values, converted[number])]
        return f"#{number} = CARTESIAN_POINT('',({','.join(repr(float(x)) for x in values)}));"

    text = re.sub(r"#(\d+) = CARTESIAN_POINT\('',\(([^)]*)\)\);", point, text)
    text = re.sub(r"CONICAL_SURFACE\('',(#\d+),([0-9.E+-]+),([0-9.E+-]+)\)",
                  lambda m: f"CONICAL_SURFACE('',{m.group(1)},{m.group(2)},"
                            f"{float(np.degrees(float(m.group(3))))!r})", text)
    radian = max(instances) + 1
    text = text.replace("( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) )",
                        f"( CONVERSION_BASED_UNIT('DEGREE',#{radian + 1}) NAMED_UNIT(#"
                        f"{radian + 2}) PLANE_ANGLE_UNIT() )")
    return text.replace("ENDSEC;\nEND-ISO", f"#{radian} = ( NAMED_UNIT(*) PLANE_ANGLE_UNIT() "
                        f"SI_UNIT($,.RADIAN.) );\n#{radian + 1} = PLANE_ANGLE_MEASURE_WITH_UNIT("
                        f"PLANE_ANGLE_MEASURE(0.01745329252),#{radian});\n#{radian + 2} = "
                        "DIMENSIONAL_EXPONENTS(0.,0.,0.,0.,0.,0.,0.);\nENDSEC;\nEND-ISO")


def test_the_same_file_in_degrees_reads_the_same(analytic, tmp_path):
    path = tmp_path / "degrees.stp"
    path.write_text(in_degrees(ANALYTIC_STEP.read_text()))
    assert "CONVERSION_BASED_UNIT('DEGREE'" in path.read_text()
    entities, report = step.read(path)
    assert report == [] and len(entities) == len(EXACT_AREAS)
    for ours, theirs in zip(entities, analytic[0], strict=True):
        assert np.allclose(ours.points, theirs.points, rtol=0, atol=1e-12 * 100)
    assert np.allclose(sorted(area(e) for e in entities), EXACT_AREAS, rtol=1e-9, atol=0)


def test_a_face_the_reader_cannot_bound_is_skipped_with_its_reason(tmp_path):
    """The sphere's face (one VERTEX_LOOP: the whole sphere) made a cylinder's: no edges bound
    it, so it is skipped, counted, named; the other faces are read."""
    text = ANALYTIC_STEP.read_text()
    changed = re.sub(r"SPHERICAL_SURFACE\('',(#\d+),7\.\)", r"CYLINDRICAL_SURFACE('',\1,7.)",
                     text)
    assert changed != text
    path = tmp_path / "unbounded.stp"
    path.write_text(changed)
    entities, report = step.read(path)
    assert len(entities) == len(EXACT_AREAS) - 1
    assert report == ["skipped 1 x ADVANCED_FACE: a CYLINDRICAL_SURFACE bounded by vertices "
                      "alone (no edges)"]


def test_a_fitted_trim_follows_the_exact_curve_on_the_surface():
    """A helix's pcurve on a cylinder (u from 0.3 to 5.9 while v climbs 0 to 4, a diagonal
    LINE in (angle, height): no iso-line) fitted into the NURBS's parameters (trims.
    fitted_curve): on the surface, within FIT_TOLERANCE of the size of sigma(c(t)) between the
    fit's own samples too, its ends exact; the angle unit of a file without one is radians."""
    from offset_inspector.core.formats.step import _Model, parse
    from offset_inspector.core.splines import revolution
    text = ("ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n#1 = CARTESIAN_POINT('',(1.,2.,3.));\n"
            "#2 = DIRECTION('',(0.,0.6,0.8));\n#3 = DIRECTION('',(1.,0.,0.));\n"
            "#4 = AXIS2_PLACEMENT_3D('',#1,#2,#3);\n#5 = CYLINDRICAL_SURFACE('',#4,2.5);\n"
            "ENDSEC;\nEND-ISO-10303-21;\n")
    model = _Model(parse(text), "helix.stp")
    assert step_analytic.angle_unit(model) == 1.0
    cylinder = step_analytic.Analytic(model, 5, "test", 1.0)
    box = ((0.0, 2 * np.pi), (-1.0, 5.0))
    nurbs = cylinder.nurbs(box, "cylinder")
    helix = revolution.line((0.3, 0.0), (5.9, 4.0))
    tolerance = trims.FIT_TOLERANCE * bounding_box_diagonal(nurbs)
    fit = trims.fitted_curve(helix, cylinder.angle_maps(box), nurbs, tolerance)
    t = np.linspace(0.0, 1.0, 1001)
    exact = cylinder.evaluate(*helix.evaluate(t).T)
    assert np.linalg.norm(nurbs.evaluate(*fit.evaluate(t).T) - exact, axis=1).max() <= tolerance
    ends = nurbs.evaluate(*fit.evaluate(fit.domain).T)
    assert np.abs(ends - cylinder.evaluate([0.3, 5.9], [0.0, 4.0])).max() <= 1e-13
    # the fit's pieces end where the helix crosses the angle map's joins (pi/2, pi, 3 pi/2)
    crossings = (np.array([np.pi / 2, np.pi, 1.5 * np.pi]) - 0.3) / 5.6
    assert all(np.isclose(fit.knots, c, rtol=0, atol=1e-13).sum() == 3 for c in crossings)
