"""`python <repo> offset IN.json --method elber ...` end to end, in a subprocess."""
import numpy as np

from offset_inspector.core.formats import exchange
from offset_inspector.core.models import primitives
from offset_inspector.core.splines.bspline import BSplineCurve
from offset_inspector.core.formats.exchange import ScalarSpline

from .test_cli import assert_refused, run


def test_elber_offset_writes_entities_that_carry_their_bound(tmp_path):
    source, out = tmp_path / "in.json", tmp_path / "out.json"
    curve = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1],
                         [[0, 0], [1, 0.3], [2, -0.2], [3, 0.4], [4, 0]], name="profile")
    exchange.write(source, [primitives.torus(2.0, 0.5), curve])
    result = run("offset", source, "--method", "elber", "--distance", "0.1", "--tolerance",
                 "1e-3", "--fit", "polygon", "--no-trim", "-o", out)
    assert result.returncode == 0, result.stderr
    written = exchange.read(out)
    assert [e.name for e in written] == ["torus.offset", "profile.offset"]
    for entity in written:
        assert entity.meta["method"] == "elber" and entity.meta["fit"] == "polygon"
        assert 0 < entity.meta["certified_bound"] <= 1e-3
        assert f"certified_bound={entity.meta['certified_bound']}" in result.stdout
    torus = written[0]
    u = np.linspace(0, 1, 101)
    p = torus.evaluate(u, u, grid=True)
    tube = np.hypot(np.hypot(p[..., 0], p[..., 1]) - 2.0, p[..., 2])
    assert np.abs(tube - 0.6).max() <= torus.meta["certified_bound"]


def test_elber_offset_with_a_distance_field_file_and_no_distance(tmp_path):
    source, field, out = tmp_path / "in.json", tmp_path / "d.json", tmp_path / "out.json"
    exchange.write(source, [primitives.cylinder(1.0, 2.0)])
    exchange.write(field, [ScalarSpline((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]),
                                        [[0.1, 0.1], [0.3, 0.3]], name="ramp")])
    result = run("offset", source, "--method", "elber", "--distance-field", field,
                 "--tolerance", "1e-3", "-o", out)  # the field is the distance
    assert result.returncode == 0, result.stderr
    (cylinder,) = exchange.read(out)
    assert cylinder.meta["distance_field"] == "ramp" and "distance" not in cylinder.meta
    assert cylinder.meta["distance_range"] == [0.1, 0.3]
    assert cylinder.meta["certified_bound"] <= 1e-3
    # the field alone is the distance: radius 1 + d(u), d running from 0.1 to 0.3 along u
    u = np.linspace(0, 1, 41)
    p = cylinder.evaluate(u, u, grid=True)
    radius = np.hypot(p[..., 0], p[..., 1])
    assert np.abs(radius - (1.1 + 0.2 * u[:, None])).max() <= 1e-3


def test_bad_tolerance_and_non_planar_curve_exit_2_with_one_line(tmp_path):
    source, out = tmp_path / "in.json", tmp_path / "out.json"
    exchange.write(source, [primitives.torus()])
    for bad in ("0", "-1", "nan"):
        assert_refused(run("offset", source, "--method", "elber", "--distance", "0.1",
                           "--tolerance", bad, "-o", out), "tolerance")
    helix = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [[1, 0, 0], [1, 1, 0.3], [0, 1, 0.6],
                                                      [-1, 1, 1.0]], name="helix")
    exchange.write(source, [helix])
    assert_refused(run("offset", source, "--method", "elber", "--distance", "0.1", "-o", out),
                   "helix: the curve is not planar")
    assert not out.exists()


def test_nan_in_the_file_exits_2_with_one_line(tmp_path):
    source, out = tmp_path / "in.json", tmp_path / "out.json"
    exchange.write(source, [primitives.torus()])
    text = source.read_text()
    first = text.index('"points": [[[') + len('"points": [[[')
    source.write_text(text[:first] + "NaN" + text[text.index(",", first):])
    assert_refused(run("offset", source, "--method", "elber", "--distance", "0.1", "-o", out),
                   "NaN")
    assert not out.exists()
