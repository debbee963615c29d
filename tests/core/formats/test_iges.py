"""IGES files read by core.formats.iges, on a real file written by another program: the
impeller that ships with pyiges (examples/impeller.igs, SolidWorks 2010, millimetres: 277
trimmed surfaces (144), 247 of them on rational B-spline surfaces (128), 30 on surfaces of
revolution (120: a line 110 turned about an axis 110, exact rational NURBS); 2342 B-spline
curves (126)). The numbers are compared with pyiges's own parse of the same entities, and the
trimming loops with the file's own 3-D edge curves (the 142's model-space curves C, made of
126 / 110 / 100 pieces, some moved by 124 transformations): S(B(t)) must lie on C, on the
surfaces of revolution too (their (t, theta) loops mapped into the NURBS's parameters)."""
import pathlib

import numpy as np
import pyiges
import pytest
from pyiges import examples

from offset_inspector.core.formats import exchange
from offset_inspector.core.splines.bspline import bounding_box_diagonal
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import iges, trims

IMPELLER = pathlib.Path(examples.impeller)


@pytest.fixture(scope="module")
def impeller():
    entities, report = iges.read(IMPELLER)
    return entities, report, pyiges.read(str(IMPELLER))


def test_every_b_spline_surface_is_read_and_the_rest_reported(impeller):
    entities, report, doc = impeller
    assert len(entities) == 277
    assert all(e.kind == "bspline_surface" and e.trims for e in entities)
    revolved = [e for e in entities if base_kind(e, doc) == 120]
    fitted = sum("trims_fitted" in e.meta for e in revolved)
    assert len(revolved) == 30 and 0 < fitted < 30
    assert report == [
        "skipped 1 x entity 314 (color definition): not geometry the engine reads",
        f"read {fitted} x entity 144 (trimmed surface) on a surface of revolution with a trim "
        "fitted (a curve not along its angles, within 1e-09 of its size: meta trims_fitted)"]
    assert sum(len(loop) for e in entities if base_kind(e, doc) == 128 for loop in e.trims) \
        == 1250
    assert sum(len(e.trims) - 1 for e in entities) == 2  # two faces with a hole
    meta = entities[0].meta
    assert (meta["units"], meta["unit_scale"], meta["source_format"]) == ("mm", 0.001, "iges")


def base_kind(surface, doc):
    """The entity type of the surface a read face's 144 trims."""
    trimmed = doc[int(surface.meta["source_entity"][1:])]
    return doc[int(trimmed.parameters[0][1])].d["entity_type_number"]


def test_control_nets_are_pyiges_s_numbers(impeller):
    """Our slicing of the raw parameters against pyiges's parse: degrees, counts, knots,
    weights and control points (IGES runs the first index fastest)."""
    entities, _, doc = impeller
    for surface in (e for e in entities if base_kind(e, doc) == 128):
        trimmed = doc[int(surface.meta["source_entity"][1:])]
        base = doc[int(trimmed.parameters[0][1])]
        assert surface.degree == (base.m1, base.m2)
        assert surface.shape == (base.k1 + 1, base.k2 + 1)
        for axis, knots in enumerate((base.knot1, base.knot2)):
            assert len(surface.knots[axis]) == surface.shape[axis] + surface.degree[axis] + 1
            assert np.array_equal(surface.knots[axis], knots)
        net = base.control_points().reshape(base.k2 + 1, base.k1 + 1, 3).transpose(1, 0, 2)
        assert np.array_equal(surface.points, net)
        weights = np.ones(surface.shape) if surface.weights is None else surface.weights
        assert np.array_equal(weights, np.reshape(base.weights, (base.k2 + 1, base.k1 + 1)).T) \
            or base.flag3  # polynomial: weights ignored
    assert sum(s.weights is not None for s in entities) > 0  # rational ones are among them


def test_loops_are_closed_inside_the_domain_and_oriented(impeller):
    entities, _, _ = impeller
    worst_uv, worst_model = 0.0, 0.0
    for surface in entities:
        (u0, u1), (v0, v1) = surface.domain
        size = max(u1 - u0, v1 - v0)
        for index, loop in enumerate(surface.trims):
            worst_uv = max(worst_uv, trims.gaps(loop).max() / size)
            worst_model = max(worst_model, trims.model_gaps(surface, loop).max()
                              / bounding_box_diagonal(surface))
            p = trims.loop_polygon(loop)
            # inside within the reader's DOMAIN_TOLERANCE (the file's angles on its surfaces of
            # revolution pass 2 pi by up to 7e-8: SolidWorks' rounding)
            margin = trims.DOMAIN_TOLERANCE * size
            assert (p[:, 0] >= u0 - margin).all() and (p[:, 0] <= u1 + margin).all()
            assert (p[:, 1] >= v0 - margin).all() and (p[:, 1] <= v1 + margin).all()
            assert (trims.signed_area(loop) > 0) == (index == 0)
    # the file's own closure (SolidWorks' modelling tolerance), measured
    assert worst_uv < 5e-3 and worst_model < 1e-3


def test_trims_on_the_surface_lie_on_the_file_s_3d_edges(impeller):
    """S(B(t)) against the 142's model-space curve C (an independent record of the same edge):
    checks the net's ordering, the weights, u against v and the 124 transformations of C."""
    entities, _, doc = impeller
    reader = iges._Reader(str(IMPELLER), doc, {})
    worst, checked, moved = 0.0, 0, 0
    for surface in entities[::5]:
        trimmed = doc[int(surface.meta["source_entity"][1:])]
        p = [int(x) for x in trimmed.parameters[0][1:] if x.strip()]
        boundaries = [p[3]] + p[4:4 + p[2]]
        for loop, pointer in zip(surface.trims, boundaries):
            c_pointer = int(doc[pointer].parameters[0][4])
            c_entity = doc[c_pointer]
            members = [doc[int(x)] for x in c_entity.parameters[0][2:]]
            moved += sum(bool(m.d["transform"]) for m in members)
            edge = np.concatenate([c.evaluate(np.linspace(*c.domain, 400))
                                   for c in reader.curves(c_entity)])
            uv = trims.loop_polygon(loop)
            on_surface = surface.evaluate(uv[:, 0], uv[:, 1])
            distance = np.linalg.norm(on_surface[:, None] - edge[None], axis=2).min(axis=1)
            worst = max(worst, distance.max() / bounding_box_diagonal(surface))
            checked += 1
    assert checked >= 50 and moved > 0
    assert worst < 2e-3, worst


def test_surfaces_of_revolution_are_their_generatrix_turned_and_trimmed_on_their_edges(
        impeller):
    """Each 120's NURBS: every point at the distance from the axis and the height along it of
    the generatrix's point at its v (a line 110 turned about a line 110: the whole turn); its
    loops S(B(t)) on the 142's model-space curves C, sampled densely (4000 points a curve)."""
    entities, _, doc = impeller
    reader = iges._Reader(str(IMPELLER), doc, {})
    worst = 0.0
    for surface in (e for e in entities if base_kind(e, doc) == 120):
        trimmed = doc[int(surface.meta["source_entity"][1:])]
        revolution = doc[int(trimmed.parameters[0][1])]
        (axis,) = reader.curves(doc[int(revolution.parameters[0][1])])
        (generatrix,) = reader.curves(doc[int(revolution.parameters[0][2])])
        start, direction = axis.points[0], axis.points[1] - axis.points[0]
        direction = direction / np.linalg.norm(direction)

        def radius_height(points):
            relative = points - start
            height = relative @ direction
            return np.linalg.norm(relative - np.outer(height, direction), axis=1), height

        (u0, u1), (v0, v1) = surface.domain
        u, v = (a.ravel() for a in np.meshgrid(np.linspace(u0, u1, 31),
                                               np.linspace(v0, v1, 31)))
        size = bounding_box_diagonal(surface)
        ours, theirs = radius_height(surface.evaluate(u, v)), radius_height(generatrix.evaluate(v))
        assert np.abs(np.subtract(ours, theirs)).max() <= 1e-12 * size
        p = [int(x) for x in trimmed.parameters[0][1:] if x.strip()]
        for loop, pointer in zip(surface.trims, [p[3]] + p[4:4 + p[2]]):
            c_entity = doc[int(doc[pointer].parameters[0][4])]
            edge = np.concatenate([c.evaluate(np.linspace(*c.domain, 4000))
                                   for c in reader.curves(c_entity)])
            uv = trims.loop_polygon(loop)
            on_surface = surface.evaluate(uv[:, 0], uv[:, 1])
            distance = np.linalg.norm(on_surface[:, None] - edge[None], axis=2).min(axis=1)
            worst = max(worst, distance.max() / size)
    assert worst < 2e-4, worst  # the edges' sampling (10 times coarser: 10 times larger)


def test_impeller_through_the_exchange_format_is_exact(impeller, tmp_path):
    entities, _, _ = impeller
    path = tmp_path / "impeller.json"
    exchange.write(path, entities[:40])
    back = exchange.read(path)
    assert exchange.dumps(back) == path.read_text(encoding="utf-8")
    for a, b in zip(entities[:40], back, strict=True):
        assert np.array_equal(a.points, b.points)
        assert [len(loop) for loop in a.trims] == [len(loop) for loop in b.trims]
        assert all(np.array_equal(x.points, y.points)
                   for la, lb in zip(a.trims, b.trims) for x, y in zip(la, lb))


# ------------------------------------------------------------------------- bad input

def lines():
    return IMPELLER.read_text(encoding="latin-1").splitlines(keepends=True)


def test_truncated_file_is_one_clear_error(tmp_path):
    path = tmp_path / "cut.igs"
    text = lines()
    path.write_text("".join(text[:len(text) // 2]), encoding="latin-1")
    with pytest.raises(InputError, match=r"cut\.igs: the file is truncated: it has no Terminate"):
        iges.read(path)
    path.write_text("".join(text[:-40] + text[-1:]), encoding="latin-1")
    with pytest.raises(InputError, match=r"truncated or corrupted: its Terminate record counts "
                                         r"39952 P lines, the file holds 39913"):
        iges.read(path)


def test_corrupted_parameters_are_one_clear_error(tmp_path):
    path = tmp_path / "bad.igs"
    text = lines()
    row = next(i for i, line in enumerate(text) if line.startswith("128,3,3,3,3"))
    text[row] = "128,3,3,3,3,0,0,0,0,0,0.,0.,0.,0.,1.,1.,1.,x.,0.,0.,0.,0.,1.,".ljust(64) \
        + text[row][64:]
    path.write_text("".join(text), encoding="latin-1")
    with pytest.raises(InputError, match=r"bad\.igs: a corrupted IGES file: the parameters of "
                                         r"1 entities cannot be read"):
        iges.read(path)


def test_counts_not_matching_the_control_net_are_refused(tmp_path):
    """A degree lowered by one: pyiges slices whatever is there; the reader counts."""
    path = tmp_path / "count.igs"
    text = lines()
    row = next(i for i, line in enumerate(text) if line.startswith("128,3,3,3,3"))
    text[row] = text[row].replace("128,3,3,3,3", "128,3,3,2,3", 1)
    path.write_text("".join(text), encoding="latin-1")
    message = (r"entity 128 at directory line 3: degrees \(2, 3\) and 4 x 4 control points "
               r"need 92 parameters \(knots, weights, points, ranges, then optional pointer "
               r"groups\), it has 93")
    with pytest.raises(InputError, match=message):
        iges.read(path)


def test_not_an_iges_file(tmp_path):
    path = tmp_path / "model.igs"
    path.write_text('{"format": "offset-inspector"}\n')
    with pytest.raises(InputError, match=r"model\.igs: not an IGES file"):
        iges.read(path)
    with pytest.raises(InputError, match=r"missing\.igs: cannot read"):
        iges.read(tmp_path / "missing.igs")


def independent(text, kind, count):
    """The first `count` directory entries of entity `kind` made independent (status 00, so
    the reader takes them as entities of their own), with their sequence numbers."""
    numbers = []
    for i, line in enumerate(text):
        if len(numbers) < count and line[72] == "D" and line[:8].strip() == str(kind) \
                and line[64:66] == "01" and line[66:68] == "01":
            text[i] = line[:64] + "00" + "00" + line[68:]
            numbers.append(int(line[73:80]))
    return numbers


def test_independent_curves_arcs_moved_by_their_transformations(tmp_path):
    """126 curves and 100 arcs (those with a 124) made independent: read as 3-D curves, the
    126 with pyiges's numbers, each arc a circle arc about its transformed centre."""
    text = lines()
    curves = independent(text, 126, 3)
    moved = [int(line[73:80]) for line in text if line[72] == "D" and line[:8].strip() == "100"
             and line[48:56].strip() not in ("", "0")][:4]
    for i, line in enumerate(text):
        if line[72] == "D" and int(line[73:80]) in moved:
            text[i] = line[:64] + "0000" + line[68:]
    path = tmp_path / "curves.igs"
    path.write_text("".join(text), encoding="latin-1")
    entities, _ = iges.read(path)
    found = {e.meta["source_entity"]: e for e in entities if e.kind == "bspline_curve"}
    assert set(found) == {f"D{n}" for n in curves + moved}
    doc = pyiges.read(str(path))
    for n in curves:
        theirs, ours = doc[n], found[f"D{n}"]
        assert ours.degree == theirs.M and np.array_equal(ours.knots, theirs.T)
        assert np.array_equal(ours.points, np.array(theirs.control_points))
    for n in moved:
        arc, ours = doc[n], found[f"D{n}"]
        t = doc[arc.d["transform"]]
        r = np.array([[t.r11, t.r12, t.r13], [t.r21, t.r22, t.r23], [t.r31, t.r32, t.r33]],
                     dtype=float)
        offset = np.array([t.t1, t.t2, t.t3], dtype=float)
        p = [float(x) for x in arc.parameters[0][1:8]]
        center = r @ np.array([p[1], p[2], p[0]]) + offset
        start = r @ np.array([p[3], p[4], p[0]]) + offset
        end = r @ np.array([p[5], p[6], p[0]]) + offset
        samples = ours.evaluate(np.linspace(*ours.domain, 50))
        radius = np.linalg.norm(start - center)
        assert np.allclose(np.linalg.norm(samples - center, axis=1), radius, rtol=1e-12)
        ends = ours.evaluate(ours.domain)
        assert np.linalg.norm(ends[0] - start) < 1e-12 * radius
        # the file's end point is on the circle to its own rounding (15 digits)
        assert np.linalg.norm(ends[1] - end) < 1e-9 * radius, np.linalg.norm(ends[1] - end)
