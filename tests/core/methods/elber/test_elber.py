"""Elber-Cohen offsets (core/methods/elber/elber.py): the certificate is exact and never below the
error,
Alg. 2.1 reaches the tolerance, variable distance, folds, refusals."""
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.formats import bpt
from offset_inspector.core.methods.elber import elber
from offset_inspector.core.models import primitives
from offset_inspector.core.splines import knot_ops
from offset_inspector.core.splines.bspline import BSplineCurve, BSplineSurface
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats.exchange import ScalarSpline

from ....conftest import TEAPOT
from ....support import flat_patch, planar_cross, wavy_sheet


def diagonal(entity):
    points = entity.points.reshape(-1, entity.points.shape[-1])
    return float(np.linalg.norm(np.ptp(points, axis=0)))


def dense(domain, count):
    return np.linspace(domain[0], domain[1], count)


def exact_offset(base, params, distance):
    """S and S + d N at the parameters (curves: N_o = +z x T in the xy plane)."""
    if isinstance(base, BSplineSurface):
        normals, degenerate, ders = base.normals(*params, grid=True)
        assert not degenerate.any()
        return ders[0, 0], ders[0, 0] + distance[..., None] * normals, normals
    ders = base.derivatives(params[0], 1)
    tangent = ders[1] / np.linalg.norm(ders[1], axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]] + (
        [0 * tangent[:, 2]] if tangent.shape[1] == 3 else []), axis=1)  # +z x T, xy plane
    return ders[0], ders[0] + distance[..., None] * normal, normal


def sampled(base, result, distance_of, count=401):
    """(radial error, distance from S + d N, tangential deviation) by dense sampling."""
    if isinstance(base, BSplineSurface):
        params = tuple(dense(dom, count // 2) for dom in base.domain)
        approx = result.evaluate(*params, grid=True)
    else:
        params = (dense(base.domain, 20 * count),)
        approx = result.evaluate(params[0])
    d = distance_of(params)
    points, offset, normals = exact_offset(base, params, d)
    delta = approx - points
    radial = np.abs(np.linalg.norm(delta, axis=-1) - np.abs(d))
    along = np.sum(delta * normals, axis=-1)
    tangential = np.linalg.norm(delta - along[..., None] * normals, axis=-1)
    return radial.max(), np.linalg.norm(approx - offset, axis=-1).max(), tangential.max()


def constant(d):
    return lambda params: np.full(tuple(len(p) for p in params), d)


def check_certificate(base, result, distance_of, tolerance):
    """certified_bound bounds the distance from the exact offset point S + d N (sampled densely
    here, independently of the certificate code) and is within the tolerance, certified
    everywhere (no sampled spans); certified_radial_bound bounds the radial error (Eqs. 5-7)."""
    meta = result.meta
    radial, distance, _ = sampled(base, result, distance_of)
    assert radial <= meta["certified_radial_bound"] * (1 + 1e-9) + 1e-13
    assert "sampled_spans" not in meta, meta.get("sampled_regions")
    bound = meta["certified_bound"]
    assert distance <= bound * (1 + 1e-9) + 1e-13
    assert meta["certified_radial_bound"] <= bound * (1 + 1e-12) + 1e-15
    assert bound <= tolerance
    assert meta["max_error"] <= bound * (1 + 1e-9) + 1e-13
    # within the tolerance: the only flags allowed are folds and loops (S + d N's own)
    assert all("fold" in f or "flips" in f or "not the true offset" in f
               for f in meta["flags"]), meta["flags"]
    return bound


# ---------------------------------------------------------------- random curves and surfaces

def graph_curve(rng, degree, rational):
    """A regular planar curve: x increasing, y random."""
    n = degree + 1 + int(rng.integers(0, 5))
    x = np.cumsum(rng.uniform(0.5, 1.5, n))
    y = rng.normal(scale=0.4, size=n)
    inner = np.sort(rng.uniform(0.05, 0.95, n - degree - 1))
    knots = np.r_[np.zeros(degree + 1), inner, np.ones(degree + 1)]
    weights = rng.uniform(0.5, 2.0, n) if rational else None
    return BSplineCurve(degree, knots, np.stack([x, y], axis=1), weights)


def graph_surface(rng, degrees, rational):
    """A height field z(x, y) over a perturbed grid: regular, normals defined; random
    non-uniform inner knots, one span when linear (a bilinear patch: more would crease it)."""
    shape = [p + 1 + (0 if p == 1 else int(rng.integers(0, 3))) for p in degrees]
    x, y = np.meshgrid(np.linspace(0, 1, shape[0]), np.linspace(0, 1, shape[1]), indexing="ij")
    z = rng.normal(scale=0.08, size=shape)
    knots = [np.r_[np.zeros(p + 1), np.sort(rng.uniform(0.1, 0.9, n - p - 1)), np.ones(p + 1)]
             for p, n in zip(degrees, shape)]
    weights = rng.uniform(0.6, 1.6, shape) if rational else None
    return BSplineSurface(degrees, knots, np.stack([x, y, z], axis=-1), weights)


@settings(max_examples=20)
@given(seed=st.integers(0, 2 ** 32 - 1), degree=st.integers(2, 3), rational=st.booleans(),
       fraction=st.floats(0.01, 0.1), sign=st.sampled_from([-1.0, 1.0]),
       fit=st.sampled_from(["polygon", "interpolate", None]))
def test_curve_bound_is_never_below_the_sampled_error(seed, degree, rational, fraction, sign,
                                                      fit):
    rng = np.random.default_rng(seed)
    curve = graph_curve(rng, degree, rational)
    d, tolerance = sign * fraction * diagonal(curve), 1e-3 * diagonal(curve)
    (result,) = elber.offset_entities([curve], d, tolerance, fit=fit, trim=False)
    assert result.domain == curve.domain and result.degree == degree
    check_certificate(curve, result, constant(d), tolerance)  # regular: certified everywhere


@settings(max_examples=8)
@given(seed=st.integers(0, 2 ** 32 - 1), degrees=st.sampled_from([(2, 2), (3, 3), (3, 2)]),
       rational=st.booleans(), fraction=st.floats(0.01, 0.05),
       sign=st.sampled_from([-1.0, 1.0]), fit=st.sampled_from(["polygon", "interpolate"]))
def test_surface_bound_is_never_below_the_sampled_error(seed, degrees, rational, fraction,
                                                        sign, fit):
    rng = np.random.default_rng(seed)
    surface = graph_surface(rng, degrees, rational)
    d, tolerance = sign * fraction * diagonal(surface), 1e-3 * diagonal(surface)
    (result,) = elber.offset_entities([surface], d, tolerance, fit=fit)
    assert result.domain == surface.domain and result.degree == degrees
    check_certificate(surface, result, constant(d), tolerance)  # certified everywhere


def _pieces_as_spline(pieces, breaks, dims):
    """Bernstein-first pieces as a B-spline net (knot_ops.assemble_net's layout)."""
    layout = np.moveaxis(pieces, tuple(range(dims)), tuple(range(dims, 2 * dims)))
    return knot_ops.assemble_net(layout[..., None], breaks)


@pytest.mark.parametrize("rational", [False, True])
def test_eps_is_the_exact_spline_of_eqs_5_and_6(rational):
    """eps w^2 = ||A_h - S_h||^2 - d(u, v)^2 w^2 (Eqs. 5, 6 with a field, Sec. 3) as exact
    Bezier pieces: equal to the sampled expression at random parameters to 1e-12."""
    rng = np.random.default_rng(5)
    surface = graph_surface(rng, (3, 2), rational)
    field = ScalarSpline((1, 2), ([0, 0, 0.4, 1, 1], [0, 0, 0, 1, 1, 1]),
                         rng.uniform(0.02, 0.05, (3, 3)))
    problem = elber.Problem(surface, 0.0, field)
    approx, refined = elber.approximate(problem, problem.net.knots, "interpolate")
    certificate = elber.certify(problem, approx, refined)
    eps = _pieces_as_spline(certificate.eps_pieces, certificate.breaks, 2)
    w2 = _pieces_as_spline(certificate.w2_pieces, certificate.breaks, 2)
    u, v = rng.uniform(0, 1, 50), rng.uniform(0, 1, 50)
    from offset_inspector.core.splines.algebra import TensorSpline
    A = TensorSpline(approx.degrees, approx.knots, approx.coeffs)
    S = TensorSpline(refined.degrees, refined.knots, refined.coeffs)
    E = TensorSpline(eps.degrees, eps.knots, eps.coeffs)
    W2 = TensorSpline(w2.degrees, w2.knots, w2.coeffs)
    a, s = A.evaluate(u, v), S.evaluate(u, v)
    d = field.evaluate(u, v)
    expected = np.sum((a[:, :3] - s[:, :3]) ** 2, axis=1) - d ** 2 * a[:, 3] ** 2
    scale = np.abs(expected).max()
    assert np.allclose(E.evaluate(u, v)[:, 0], expected, rtol=0, atol=1e-12 * scale)
    assert np.allclose(W2.evaluate(u, v)[:, 0], a[:, 3] ** 2, rtol=0, atol=1e-12)


def test_radial_bound_solves_eq_7():
    """|r^2 - d^2| <= b gives | r - |d| | <= the bound for every r, attained at r^2 = d^2 - b
    when d^2 >= b; sqrt(b) when d = 0."""
    rng = np.random.default_rng(4)
    for d in (0.0, 1e-3, 0.5, 3.0):
        for b in (1e-8, 1e-3, 0.1, 1.0):
            bound = elber.radial_bound(np.array([b]), np.array([d]))[0]
            r2 = rng.uniform(max(0.0, d * d - b), d * d + b, 2000)
            gap = np.abs(r2 - d * d) / (np.sqrt(r2) + d)  # | r - d |, free of cancellation
            assert np.all(gap <= bound * (1 + 1e-12))
            if d * d >= b:
                assert b / (d + np.sqrt(d * d - b)) == pytest.approx(min(bound, np.sqrt(b)))
    assert elber.radial_bound(np.array([0.04]), np.array([0.0]))[0] == pytest.approx(0.2)


# ---------------------------------------------------------------- the circle (Fig. 1)

@pytest.mark.parametrize("d", [0.5, -0.6])
def test_circle_fig1_decrease_of_the_radial_bound(d):
    """The paper's setting: the polygon fit refined on the radial bound alone (Fig. 1)."""
    circle = primitives.circle(1.0)
    problem = elber.Problem(circle, d, None, elber.curve_binormal(circle))
    steps = elber.refine(problem, 1e-4, "polygon", measure="radial")
    last = elber._spline(problem, steps[-1].approx, "a", {})
    t = dense(circle.domain, 40001)
    radius_error = np.abs(np.linalg.norm(last.evaluate(t)[:, :2], axis=1) - (1 - d)).max()
    bounds = np.array([step.certificate.bound for step in steps])
    assert radius_error <= bounds[-1] <= 1e-4
    assert radius_error > 0.5 * bounds[-1]  # the bound is tight, not merely safe
    # Alg. 2.1 cutting the bad spans in thirds: about an order of magnitude per iteration
    # (Fig. 1), the last step (bound within 4x of the tolerance) halves: about 4-fold
    ratios = bounds[1:] / bounds[:-1]
    assert len(bounds) >= 4 and np.all(ratios[:-1] < 0.15) and ratios[-1] < 0.3
    assert bounds[0] / bounds[-1] > 1e3


@pytest.mark.parametrize("d", [0.5, -0.6])
def test_circle_polygon_fit_within_the_tolerance_as_a_distance(d):
    """Refined on the distance from S + d N (the default measure), the paper's polygon fit
    lies within the tolerance of the offset circle at the same parameter, not only radially."""
    circle = primitives.circle(1.0)
    (result,) = elber.offset_entities([circle], d, 1e-4, fit="polygon", trim=False)
    check_certificate(circle, result, constant(d), 1e-4)
    history = np.array(result.meta["history"])
    assert result.meta["control_points"] == history[-1, 1] == result.count
    assert history[-1, 2] == result.meta["certified_bound"]


def test_circle_default_fit_interpolates_the_exact_offset_circle():
    """Interpolating at the nodes with the circle's own weights reproduces the offset circle
    (an offset circle is a circle): nine points, bound at rounding level."""
    (result,) = elber.offset_entities([primitives.circle(1.0)], 0.5, 1e-4, trim=False)
    assert result.meta["fit"] == "interpolate" and result.count == 9
    assert result.meta["certified_bound"] < 1e-14
    t = dense((0, 1), 5001)
    assert np.allclose(np.linalg.norm(result.evaluate(t)[:, :2], axis=1), 0.5, atol=1e-14)


# ---------------------------------------------------------------- surfaces

def bicubic_sheet():
    rng = np.random.default_rng(0)
    n = 7
    knots = np.r_[np.zeros(4), np.linspace(0, 1, n - 2)[1:-1], np.ones(4)]
    x, y = np.meshgrid(np.linspace(0, 10, n), np.linspace(0, 10, n), indexing="ij")
    z = rng.normal(scale=0.6, size=(n, n))
    return BSplineSurface((3, 3), (knots, knots), np.stack([x, y, z], axis=-1), name="sheet")


@pytest.mark.parametrize("relative", [1e-3, 1e-4])
def test_bicubic_sheet_both_fits(relative):
    sheet = bicubic_sheet()
    d, tolerance = 0.02 * diagonal(sheet), relative * diagonal(sheet)
    for fit in ("polygon", "interpolate"):
        (result,) = elber.offset_entities([sheet], d, tolerance, fit=fit)
        assert result.meta["fit"] == fit and result.domain == sheet.domain
        check_certificate(sheet, result, constant(d), tolerance)


def torus_patch():
    """A quarter of the rational torus (u around the tube, v a quarter turn about z)."""
    torus = primitives.torus(2.0, 0.5)
    piece = knot_ops.bezier_pieces(torus, direction=1)
    points, weights = piece.points[:, 0], piece.weights[:, 0]
    return BSplineSurface((2, 2), (torus.knots[0], [0, 0, 0, 1, 1, 1]), points, weights,
                          name="torus quarter")


@pytest.mark.parametrize("relative, fit, d", [(1e-3, "polygon", 0.3), (1e-3, "polygon", -0.3),
                                             (1e-4, "polygon", -0.3), (1e-4, None, 0.3)])
def test_rational_torus_patch(relative, fit, d):
    patch = torus_patch()
    tolerance = relative * diagonal(patch)
    (result,) = elber.offset_entities([patch], d, tolerance, fit=fit)
    assert result.rational and result.meta["fit"] == (fit or "interpolate")
    check_certificate(patch, result, constant(d), tolerance)
    u, v = (dense(dom, 101) for dom in patch.domain)
    p = result.evaluate(u, v, grid=True)
    tube = np.hypot(np.hypot(p[..., 0], p[..., 1]) - 2.0, p[..., 2])
    assert np.abs(tube - (0.5 + d)).max() <= result.meta["certified_bound"] + 1e-15
    if fit is None:  # the default keeps the fit with fewer control points: exact here
        assert result.meta["certified_bound"] < 1e-12 and result.shape == patch.shape


def test_linear_ramp_variable_distance_surface():
    """Fig. 4: d linear in u, constant in v; the bound uses the extremes of d (Sec. 3)."""
    sheet = bicubic_sheet()
    size = diagonal(sheet)
    d0, d1 = 0.01 * size, 0.05 * size
    ramp = ScalarSpline((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), [[d0, d0], [d1, d1]], name="ramp")
    tolerance = 1e-3 * size
    (result,) = elber.offset_entities([sheet], 0.0, tolerance, distance_field=ramp)
    assert result.meta["distance_field"] == "ramp"
    assert result.meta["distance_range"] == [d0, d1]

    def ramp_of(params):
        return ramp.evaluate(params[0], params[1], grid=True)
    check_certificate(sheet, result, ramp_of, tolerance)
    u = np.linspace(0, 1, 5)
    heights = result.evaluate(u, [0.5], grid=True)[:, 0, 2] - sheet.evaluate(u, [0.5],
                                                                              grid=True)[:, 0, 2]
    assert np.all(np.diff(heights) > 0)  # the offset grows along u


def test_variable_distance_curve():
    curve = graph_curve(np.random.default_rng(3), 3, True)
    field = ScalarSpline(2, [0, 0, 0, 1, 1, 1], [0.05, 0.2, 0.1])
    (result,) = elber.offset_entities([curve], 0.0, 1e-4, distance_field=field, trim=False)

    def field_of(params):
        return field.evaluate(params[0])
    check_certificate(curve, result, field_of, 1e-4)


def test_folds_of_a_sphere_offset_inwards_are_listed():
    """A sphere of radius 1 (outward normals) offset by -1.5 folds everywhere (d kappa >= 1),
    by +0.5 nowhere."""
    sphere = primitives.sphere(1.0)
    (outside,) = elber.offset_entities([sphere], 0.5, 1e-3)
    assert outside.meta["fold_regions"] == [] and outside.meta["flags"] == []
    (inside,) = elber.offset_entities([sphere], -1.5, 1e-3)
    reasons = {box["reason"] for box in inside.meta["fold_regions"]}
    assert "d * kappa >= 1" in reasons
    assert any("folds" in flag for flag in inside.meta["flags"])
    box = next(b for b in inside.meta["fold_regions"] if b["reason"] == "d * kappa >= 1")
    assert box["u"] == [0.0, 1.0] and box["v"] == [0.0, 1.0]
    assert "degenerate_points" in inside.meta  # the poles: limit normals


def test_fold_boxes_are_the_connected_regions():
    rng = np.random.default_rng(1)
    mask = rng.random((30, 40)) < 0.45
    boxes = elber._boxes(mask, (np.arange(31.0), np.arange(41.0)), "x")
    labels, count = -np.ones(mask.shape, int), 0  # reference: flood fill
    for start in zip(*np.nonzero(mask)):
        if labels[start] >= 0:
            continue
        stack, labels[start] = [start], count
        while stack:
            i, j = stack.pop()
            for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
                if 0 <= a < 30 and 0 <= b < 40 and mask[a, b] and labels[a, b] < 0:
                    labels[a, b] = count
                    stack.append((a, b))
        count += 1
    assert len(boxes) == count and sum(b["spans"] for b in boxes) == mask.sum()


# ---------------------------------------------------------------- curves: plane, trimming

def test_curve_in_a_tilted_plane_is_offset_in_its_plane():
    rng = np.random.default_rng(8)
    flat = graph_curve(rng, 3, False)
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    points = np.c_[flat.points, np.zeros(flat.count)] @ rotation.T
    tilted = BSplineCurve(3, flat.knots, points)
    (result,) = elber.offset_entities([tilted], 0.1, 1e-4, trim=False)
    normal = elber.curve_binormal(tilted)
    assert np.allclose((result.points - points[0]) @ normal, 0, atol=1e-12)
    t = dense(tilted.domain, 2001)
    ders = tilted.derivatives(t, 1)
    gap = result.evaluate(t) - ders[0]
    assert np.allclose(gap @ normal, 0, atol=1e-12)
    assert np.abs(np.linalg.norm(gap, axis=1) - 0.1).max() <= result.meta["certified_bound"]


def test_without_curve_loops_the_untrimmed_curve_is_flagged(monkeypatch):
    import offset_inspector.core.methods.elber as package
    monkeypatch.setitem(sys.modules, "offset_inspector.core.methods.elber.curve_loops", None)
    monkeypatch.delattr(package, "curve_loops", raising=False)
    curve = graph_curve(np.random.default_rng(2), 3, False)
    (result,) = elber.offset_entities([curve], 0.05, 1e-3)
    assert any("loops not trimmed" in flag for flag in result.meta["flags"])
    (untrimmed,) = elber.offset_entities([curve], 0.05, 1e-3, trim=False)
    assert not any("loops" in flag for flag in untrimmed.meta["flags"])


# ---------------------------------------------------------------- bad input, degenerate points

def test_teapot_lid_top_collapsed_edge_is_handled_and_said():
    patches = bpt.read(TEAPOT)
    collapsed = [p for p in patches
                 if any(np.ptp(row, axis=0).max() == 0 for row in (p.points[0], p.points[-1],
                                                                    p.points[:, 0],
                                                                    p.points[:, -1]))]
    lid_top = max(collapsed, key=lambda p: p.points[..., 2].max())
    tolerance = 1e-3 * diagonal(lid_top)
    (result,) = elber.offset_entities([lid_top], 0.05, tolerance)
    assert "limit normal" in result.meta["degenerate_points"]
    u, v = (dense(dom, 41) for dom in lid_top.domain)
    normals, degenerate, _ = lid_top.normals(u, v, grid=True)
    assert not degenerate.any()
    check_certificate(lid_top, result, constant(0.05), tolerance)
    # the collapsed point offsets along the limit normal, which is vertical on the lid top
    apex = lid_top.points[0, 0] if np.ptp(lid_top.points[0], axis=0).max() == 0 else None
    if apex is not None:
        assert np.allclose(result.evaluate([0.0], [0.5])[0], apex + [0, 0, 0.05], atol=tolerance)


def test_undefined_normal_is_refused_with_where():
    points = np.zeros((2, 2, 3))
    points[1, :, 0] = 1.0  # v direction collapsed everywhere: S_v = 0, no limit normal
    flat = BSplineSurface((1, 1), ([0, 0, 1, 1], [0, 0, 1, 1]), points, name="ribbon")
    with pytest.raises(InputError, match=r"ribbon: the surface normal is undefined at \(u, v\)"):
        elber.offset_entities([flat], 0.1, 1e-3)


@pytest.mark.parametrize("tolerance", [0.0, -1e-3, float("nan")])
def test_bad_tolerance_is_refused(tolerance):
    with pytest.raises(InputError, match="tolerance must be a positive length"):
        elber.offset_entities([primitives.circle()], 0.5, tolerance)


def test_non_planar_curve_unknown_options_and_kinds_are_refused():
    helix = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [[1, 0, 0], [1, 1, 0.3], [0, 1, 0.6],
                                                      [-1, 1, 1.0]], name="helix")
    with pytest.raises(InputError, match="helix: the curve is not planar"):
        elber.offset_entities([helix], 0.1, 1e-3)
    with pytest.raises(InputError, match="unknown option"):
        elber.offset_entities([primitives.circle()], 0.5, 1e-3, grid=(4, 4))
    with pytest.raises(InputError, match="fit must be one of"):
        elber.offset_entities([primitives.circle()], 0.5, 1e-3, fit="mesh")
    field = ScalarSpline(1, [0, 0, 2, 2], [0.1, 0.2], name="wrong")
    with pytest.raises(InputError, match="must share the domain"):
        elber.offset_entities([primitives.circle()], 0.0, 1e-3, distance_field=field)
    with pytest.raises(InputError, match="elber offsets B-spline surfaces and planar curves"):
        elber.offset_entities([field], 0.5, 1e-3)


def test_nan_is_refused_before_the_offset():
    points = np.zeros((4, 2))
    points[2, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], points)
    with pytest.raises(InputError, match="distance must be finite"):
        elber.offset_entities([primitives.circle()], float("nan"), 1e-3)


def test_default_tolerance_is_relative_and_said():
    sheet = bicubic_sheet()
    (result,) = elber.offset_entities([sheet], 0.2, None)
    assert result.meta["tolerance"] == pytest.approx(1e-3 * diagonal(sheet))
    assert "1e-3 of the bounding-box diagonal" in result.meta["tolerance_default"]
    assert result.meta["certified_bound"] <= result.meta["tolerance"]
    for key in ("method", "distance", "iterations", "control_points", "fit", "seconds",
                "source"):
        assert key in result.meta
    assert result.meta["method"] == "elber" and result.meta["source"] == ["sheet"]


def distance_to_curve(points, curve, samples=1500, newton=5):
    """Distances from points (m, 2) to a curve: nearest sample, then Newton on the foot point
    ((C - X) . C' = 0), clipped to the domain."""
    a, b = curve.domain
    t = np.linspace(a, b, samples)
    near = np.empty(len(points), dtype=int)
    tabulated = curve.evaluate(t)
    for lo in range(0, len(points), 500):
        chunk = points[lo:lo + 500]
        near[lo:lo + 500] = np.argmin(((chunk[:, None] - tabulated[None]) ** 2).sum(-1), axis=1)
    foot = t[near]
    for _ in range(newton):
        ders = curve.derivatives(foot, 2)
        gap = ders[0] - points
        slope = np.sum(gap * ders[1], axis=1)
        curvature = np.sum(ders[1] ** 2, axis=1) + np.sum(gap * ders[2], axis=1)
        foot = np.clip(foot - slope / np.where(curvature > 0, curvature, np.inf), a, b)
    return np.linalg.norm(curve.evaluate(foot) - points, axis=1)


def test_trimmed_offset_of_a_curvature_peak_keeps_exactly_the_valid_part():
    """Issue 3: a cubic with a curvature peak offset beyond 1/kappa (d = -0.3 towards the
    peak's centre of curvature): after core.methods.elber.curve_loops.trim no point of the result
    is closer
    to the curve than |d| - tolerance, and every valid point of the exact offset (one at least
    |d| from the curve) lies within the tolerance of the result."""
    pytest.importorskip("offset_inspector.core.methods.elber.curve_loops")
    peak = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1],
                        [[0, 0], [1, 0], [1.5, 1.2], [2, 0], [3, 0]], name="peak")
    d, tolerance = -0.3, 1e-4
    pieces = elber.offset_entities([peak], d, tolerance)
    assert all(p.meta["certified_bound"] <= tolerance for p in pieces)
    assert pieces[0].meta.get("trimmed", {}).get("local_loops")  # there was a loop to cut
    for piece in pieces:
        points = piece.evaluate(dense(piece.domain, 1500))
        assert distance_to_curve(points, peak).min() >= abs(d) - tolerance
    t = dense(peak.domain, 1500)
    _, exact, _ = exact_offset(peak, (t,), np.full(len(t), d))
    valid = exact[distance_to_curve(exact, peak) >= abs(d) - 1e-9]
    assert 0.5 * len(t) < len(valid) < 0.95 * len(t)  # the loop's points are not valid
    gaps = np.min([distance_to_curve(valid, piece) for piece in pieces], axis=0)
    assert gaps.max() <= tolerance


def test_refinement_goes_where_the_error_lives():
    """A sheet bent only along u (a cylinder-like bicubic, straight in v): Alg. 2.1 inserts
    knots in u only, and v keeps its knots."""
    u = np.linspace(0, np.pi / 2, 6)
    x, z = 10 * np.cos(u), 10 * np.sin(u)
    points = np.stack([np.repeat(x[:, None], 4, 1), np.tile(np.linspace(0, 5, 4), (6, 1)),
                       np.repeat(z[:, None], 4, 1)], axis=-1)
    knots_u = np.r_[np.zeros(4), 1 / 3, 2 / 3, np.ones(4)]
    knots_v = np.r_[np.zeros(4), np.ones(4)]
    sheet = BSplineSurface((3, 3), (knots_u, knots_v), points, name="bent")
    (result,) = elber.offset_entities([sheet], 2.0, 1e-5, fit="polygon")
    assert result.meta["iterations"] > 0 and result.meta["certified_bound"] <= 1e-5
    assert len(result.knots[0]) > len(knots_u)
    assert np.array_equal(result.knots[1], knots_v)


def test_the_size_cap_stops_refinement_and_says_so(monkeypatch):
    monkeypatch.setattr(elber, "MAX_PIECES", 16)
    (result,) = elber.offset_entities([bicubic_sheet()], 0.5, 1e-9, fit="polygon")
    assert result.meta["certified_bound"] > 1e-9
    assert any(flag.startswith("tolerance not reached") and "size cap" in flag
               for flag in result.meta["flags"]), result.meta["flags"]


def test_a_nearly_folding_curve_is_refined_to_its_tolerance():
    """Found by hypothesis: a quadratic graph whose offset nearly folds (d kappa = 0.95 at a
    knot): the paper's polygon fit adds one control point at a time and the bound barely moves
    for two refinements (0.0072, 0.0070, 0.0071), then halves; Alg. 2.1 must not give up."""
    rng = np.random.default_rng(2)
    curve = graph_curve(rng, 2, False)
    d, tolerance = -0.015625 * diagonal(curve), 1e-3 * diagonal(curve)
    (result,) = elber.offset_entities([curve], d, tolerance, fit="polygon", trim=False)
    assert not any(f.startswith("tolerance not reached") for f in result.meta["flags"])
    check_certificate(curve, result, constant(d), tolerance)


def test_refinement_that_makes_no_progress_stops_and_says_so():
    """A distance field that jumps (degree 1, a double knot at t = 0.37): the exact offset
    jumps by 0.05 there, so no refinement of a continuous A gets within 1e-3 of it (half the
    jump at best); Alg. 2.1 stops after STALL_REFINEMENTS refinements that barely help and
    says why, instead of refining to the size cap."""
    curve = graph_curve(np.random.default_rng(0), 3, False)
    step = ScalarSpline(1, [0, 0, 0.37, 0.37, 1, 1], [0.05, 0.05, 0.1, 0.1], name="step")
    (result,) = elber.offset_entities([curve], 0.0, 1e-3, distance_field=step, trim=False)
    bounds = np.array(result.meta["history"])[:, 2]
    last = bounds[-elber.STALL_REFINEMENTS - 1:]
    assert len(bounds) <= 7 and np.all(last[1:] > elber.STALL_RATIO * last[:-1])
    assert bounds[-1] >= 0.025 - 1e-9  # half the jump: no continuous curve does better
    assert any(flag.startswith("tolerance not reached") and "no progress" in flag
               for flag in result.meta["flags"]), result.meta["flags"]


def test_a_folding_offset_is_within_the_tolerance_at_the_same_parameter_and_flagged():
    """The same fold: S + d N is a smooth map even where it folds, so refined on the distance
    from it (the default) the spline follows it within the tolerance; the fold is flagged."""
    patch = bpt.read(TEAPOT)[8]
    (result,) = elber.offset_entities([patch], 0.1, None)
    assert result.meta["certified_bound"] <= result.meta["tolerance"]
    assert not any("tolerance not reached" in flag for flag in result.meta["flags"])
    assert any("folds" in flag for flag in result.meta["flags"])
    check_certificate(patch, result, constant(0.1), result.meta["tolerance"])


# ---------------------------------------------------------------- the tolerance, measured both ways

def largest_curvature(surface, count=60):
    from offset_inspector.core.splines.differential import curvatures
    u, v = (dense(dom, count) for dom in surface.domain)
    normals, _, ders = surface.normals(u, v, grid=True)
    _, _, kmin, kmax = curvatures(ders, normals)
    return float(np.max(np.abs([kmin, kmax])))


def distances_both_ways(base, result, d, count=61):
    """Independently of the certificate: result -> exact offset by the foot points on S + d N
    (core.geometry.nearest.footpoints with the distance, seeded by its own grid search), exact
    offset
    -> result by the nearest points on the result from the same parameters, on a dense grid
    each."""
    from offset_inspector.core.geometry import nearest
    u, v = (a.ravel() for a in np.meshgrid(*(dense(dom, count) for dom in base.domain),
                                           indexing="ij"))
    approx = result.evaluate(u, v)
    st = nearest.footpoints(base, approx, distance=d)
    normals, _, ders = base.normals(st[:, 0], st[:, 1])
    to_offset = np.linalg.norm(approx - ders[0, 0] - d * normals, axis=-1).max()
    normals, _, ders = base.normals(u, v)
    from_offset, _ = nearest.distances(result, ders[0, 0] + d * normals, np.column_stack([u, v]))
    return float(to_offset), float(from_offset.max())


@settings(max_examples=12)
@given(seed=st.integers(0, 2 ** 32 - 1), degrees=st.tuples(st.integers(1, 5), st.integers(1, 5)),
       rational=st.booleans(), fraction=st.floats(0.001, 0.2), sign=st.sampled_from([-1.0, 1.0]),
       exponent=st.floats(2, 5))
def test_the_distance_from_the_exact_offset_both_ways_is_within_the_certified_bound(
        seed, degrees, rational, fraction, sign, exponent):
    """Issue 10: over random surfaces (degrees 1-5, rational or not, non-uniform knots),
    distances away from folds and tolerances from 1e-2 to 1e-5 of the diagonal, the distance
    between the result and the exact offset S + d N, measured both ways by nearest points,
    is never above certified_bound, and certified_bound <= tolerance."""
    rng = np.random.default_rng(seed)
    surface = graph_surface(rng, degrees, rational)
    size = diagonal(surface)
    d, tolerance = sign * fraction * size, 10 ** -exponent * size
    from hypothesis import assume
    assume(abs(d) * largest_curvature(surface) < 0.5)  # away from folds
    (result,) = elber.offset_entities([surface], d, tolerance)
    bound = result.meta["certified_bound"]
    assert bound <= tolerance and "sampled_spans" not in result.meta
    assert not result.meta["flags"], result.meta["flags"]
    to_offset, from_offset = distances_both_ways(surface, result, d)
    assert max(to_offset, from_offset) <= bound * (1 + 1e-6) + 1e-12 * size
    assert result.meta["max_error"] <= bound * (1 + 1e-9) + 1e-13


@settings(max_examples=20)
@given(seed=st.integers(0, 2 ** 32 - 1), degree=st.integers(1, 5), rational=st.booleans(),
       fraction=st.floats(0.001, 0.2), sign=st.sampled_from([-1.0, 1.0]),
       exponent=st.floats(2, 5))
def test_curves_within_the_tolerance_as_a_distance(seed, degree, rational, fraction, sign,
                                                    exponent):
    """The same for planar curves (degree 1: one span, a segment), sampled at the same
    parameter (an upper bound of the distance both ways)."""
    rng = np.random.default_rng(seed)
    curve = graph_curve(rng, degree, rational)
    if degree == 1:
        curve = BSplineCurve(1, [0, 0, 1, 1], curve.points[:2], name="segment")
    size = diagonal(curve)
    d, tolerance = sign * fraction * size, 10 ** -exponent * size
    t = dense(curve.domain, 2001)
    ders = curve.derivatives(t, 2)
    kappa = np.abs(planar_cross(ders[1], ders[2])) / np.linalg.norm(ders[1], axis=1) ** 3
    from hypothesis import assume
    assume(abs(d) * kappa.max() < 0.5)
    (result,) = elber.offset_entities([curve], d, tolerance, trim=False)
    check_certificate(curve, result, constant(d), tolerance)


@pytest.mark.parametrize("scale", [1e-300, 1e300, 1e-150])
def test_weights_of_any_uniform_scale_give_the_same_offset(scale):
    """Issue 18: a rational spline is unchanged when all its weights are scaled by one factor;
    weights of 1e-300 or 1e300 gave NaN in the certificate (w^2 underflows / overflows). The
    offset is the same as with the weights as given, certified within the tolerance."""
    patch = torus_patch()
    scaled = BSplineSurface(patch.degree, patch.knots, patch.points, patch.weights * scale,
                            name=patch.name)
    tolerance = 1e-4 * diagonal(patch)
    (reference,) = elber.offset_entities([patch], 0.3, tolerance)
    (result,) = elber.offset_entities([scaled], 0.3, tolerance)
    assert result.meta["certified_bound"] <= tolerance
    assert result.meta["certified_bound"] == pytest.approx(reference.meta["certified_bound"],
                                                           rel=1e-6, abs=1e-15)
    u, v = (dense(dom, 31) for dom in patch.domain)
    assert np.allclose(result.evaluate(u, v, grid=True), reference.evaluate(u, v, grid=True),
                       rtol=0, atol=1e-12 * diagonal(patch))


def test_a_net_too_long_for_the_interpolating_fit_is_offset_by_the_polygon_fit():
    """Issue 18: a 20000 x 4 net ran out of memory at once (dense n x n matrices); the
    interpolating fit's dense solve is limited to INTERPOLATION_LIMIT control points a
    direction: asked for, it is refused before any work, else the polygon fit alone runs."""
    n = elber.INTERPOLATION_LIMIT + 1
    x, y = np.meshgrid(np.linspace(0, n / 10, n), np.linspace(0, 1, 4), indexing="ij")
    knots = np.r_[np.zeros(4), np.linspace(0, 1, n - 2)[1:-1], np.ones(4)]
    long = BSplineSurface((3, 3), (knots, [0, 0, 0, 0, 1, 1, 1, 1]),
                          np.stack([x, y, 0 * x], axis=-1), name="long")
    with pytest.raises(InputError, match="use fit polygon"):
        elber.offset_entities([long], 0.05, None, fit="interpolate")
    assert elber._fits_for(long, elber.FITS) == ("polygon",)
    assert elber._fits_for(bicubic_sheet(), elber.FITS) == elber.FITS


def test_loop_regions_say_where_the_offset_is_not_the_true_offset():
    """Issue 13: meta loop_regions, the (u, v) boxes where S + d N comes nearer than |d| to
    the base: all of a torus offset into its tube past the tube radius (the offset tube lies
    2 r - |d| < |d| from it), none before; two faces facing each other 0.3 apart offset toward
    each other by 0.2 loop where the OTHER face is nearer (a global loop fold_regions cannot
    see); a wavy sheet past its curvature has one region per crest."""
    torus = primitives.torus(2.0, 0.5)
    (inside,) = elber.offset_entities([torus], -0.7, 1e-3)
    (box,) = inside.meta["loop_regions"]
    assert box["u"] == [0.0, 1.0] and box["v"] == [0.0, 1.0]
    assert any("not the true offset" in flag for flag in inside.meta["flags"])
    (before,) = elber.offset_entities([torus], -0.3, 1e-3)
    assert before.meta["loop_regions"] == [] and before.meta["flags"] == []
    lower, upper = flat_patch(0.0, 2.0, 0.0, True, "lower"), flat_patch(1.0, 3.0, 0.3, False,
                                                                         "upper")
    # beyond the facing part (x in [1, 2]) a band where the other face's edge is nearer than
    # 0.2: x within sqrt(0.2^2 - 0.1^2) of it, half that in u (the faces are 2 long)
    band = 0.5 * np.sqrt(0.2 ** 2 - 0.1 ** 2)
    cell = 1.0 / elber.LOOP_SAMPLES_PER_DIRECTION
    for result, expected in zip(elber.offset_entities([lower, upper], 0.2, 1e-4),
                                ([0.5 - band, 1.0], [0.0, 0.5 + band])):
        assert result.meta["fold_regions"] == []
        (box,) = result.meta["loop_regions"]
        assert box["u"] == pytest.approx(expected, abs=cell) and box["v"] == [0, 1]
    # alone, each face is its offset's true offset's base: no loop
    (alone,) = elber.offset_entities([lower], 0.2, 1e-4)
    assert alone.meta["loop_regions"] == []
    crests = 3
    sheet = wavy_sheet(crests, 0.02)
    distance = -1.6 / (0.02 * (2 * np.pi * crests) ** 2)  # d kappa = 1.6 at the crests
    (wavy,) = elber.offset_entities([sheet], distance, 1e-4)
    assert len(wavy.meta["loop_regions"]) == crests
