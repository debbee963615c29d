"""Spline algebra: sums, products, dot products and derivatives of B-spline functions, exactly.

This is the machinery behind Elber and Cohen's offset error (their Eqs. 5-7): with A the
approximating spline and S the surface, eps = ||A - S||^2 - d^2 is itself a B-spline, whose
coefficients bound the error. Functions here are non-rational and vector valued of any
dimension: a curve is a BSplineCurve with points (n, dim) (dim 1 for a scalar function), a
surface a bspline.TensorSpline with coeffs (nu, nv, dim) (a non-rational BSplineSurface, the 3-D
one, is accepted too). A rational spline enters as its quotient form: rational_parts gives (w P, w).
"""
from __future__ import annotations

import numpy as np

from . import bezier, knot_ops
from .bspline import BSplineCurve, BSplineSurface, TensorSpline
from ..errors import InputError
from .knot_ops import Net
from .types import Knots

# what the operations take: non-rational curves and tensor splines (a non-rational
# BSplineSurface is one); they give curves and TensorSplines
Function = BSplineCurve | TensorSpline
Result = BSplineCurve | TensorSpline


# ---------------------------------------------------------------- functions <-> nets

def _net(f):
    if isinstance(f, (BSplineCurve, TensorSpline)):
        if f.rational:
            raise InputError(f"{f.name}: a rational spline enters the algebra as "
                             "rational_parts(spline) = (numerator, weight)")
        net = knot_ops.as_net(f)
        return Net(net.degrees, net.knots, f.points)
    raise InputError(f"algebra: expected a BSplineCurve, BSplineSurface or TensorSpline, "
                     f"got {type(f).__name__}")


def _function(net, name="function"):
    if len(net.degrees) == 1:
        return BSplineCurve(net.degrees[0], net.knots[0], net.coeffs, name=name)
    return TensorSpline(net.degrees, net.knots, net.coeffs, name=name)


def as_function(spline: Function) -> Result:
    """A non-rational curve or surface as an algebra function (surfaces become TensorSplines)."""
    return _function(_net(spline), spline.name)


def _pair(f, g):
    a, b = _net(f), _net(g)
    if len(a.degrees) != len(b.degrees):
        raise InputError(f"algebra: cannot combine a curve with a surface ({f.name}, {g.name})")
    return a, b


def _check_dims(a, b, f, g, allow_scalar):
    da, db = a.coeffs.shape[-1], b.coeffs.shape[-1]
    if da != db and not (allow_scalar and 1 in (da, db)):
        raise InputError(f"algebra: {f.name} has {da} components and {g.name} has {db}")


# ---------------------------------------------------------------- linear operations

def add(f: Function, g: Function) -> Result:
    """f + g on the merged knot vectors (both elevated to the higher degree first)."""
    a, b = _pair(f, g)
    _check_dims(a, b, f, g, allow_scalar=False)
    a, b = knot_ops.merge_nets(a, b)
    return _function(Net(a.degrees, a.knots, a.coeffs + b.coeffs), "sum")


def scale(f: Function, factor: float) -> Result:
    """factor * f, factor a number."""
    net = _net(f)
    return _function(Net(net.degrees, net.knots, float(factor) * net.coeffs), f.name)


def subtract(f: Function, g: Function) -> Result:
    """f - g."""
    return add(f, scale(g, -1.0))


# ---------------------------------------------------------------- products

def product_knots(knots_f: Knots, p: int, knots_g: Knots, q: int) -> Knots:
    """Knots of the product of a degree-p and a degree-q clamped spline on one domain.

    Where f has a knot of multiplicity m_f it is C^(p - m_f), g is C^(q - m_g); the product is
    C^min of those, so its knot needs multiplicity p + q - min(...) = max(q + m_f, p + m_g)
    (a term only where that spline has the knot); the ends p + q + 1 times.
    """
    values = np.union1d(knots_f, knots_g)
    m_f = np.searchsorted(knots_f, values, "right") - np.searchsorted(knots_f, values, "left")
    m_g = np.searchsorted(knots_g, values, "right") - np.searchsorted(knots_g, values, "left")
    need = np.maximum(np.where(m_f > 0, q + m_f, 0), np.where(m_g > 0, p + m_g, 0))
    need = np.minimum(need, p + q + 1)
    need[[0, -1]] = p + q + 1
    return np.repeat(values, need)


def _multiply_nets(a, b):
    """Product net: both cut into Bezier pieces on common breaks, multiplied piece by piece with
    the Bernstein product formula (bezier.product), reassembled and reduced to product_knots."""
    a, b = knot_ops.clamp_net(a), knot_ops.clamp_net(b)
    dims = len(a.degrees)
    for direction in range(dims):
        knot_ops.check_same_domain(a, b, direction)
    breaks = tuple(np.union1d(ka, kb) for ka, kb in zip(a.knots, b.knots))
    pieces_a, _ = knot_ops.bezier_net(a, breaks)
    pieces_b, breaks = knot_ops.bezier_net(b, breaks)
    first = tuple(range(dims, 2 * dims))
    front = tuple(range(dims))
    product = bezier.product(np.moveaxis(pieces_a, first, front),
                             np.moveaxis(pieces_b, first, front), naxes=dims)
    fine = knot_ops.assemble_net(np.moveaxis(product, front, first), breaks)
    target = tuple(product_knots(ka, p, kb, q)
                   for ka, p, kb, q in zip(a.knots, a.degrees, b.knots, b.degrees))
    return knot_ops.coarsen_net(fine, target)


def multiply(f: Function, g: Function) -> Result:
    """The product f * g as a B-spline of degree p + q, exact (componentwise for vectors; a
    scalar function times a vector one scales it)."""
    a, b = _pair(f, g)
    _check_dims(a, b, f, g, allow_scalar=True)
    return _function(_multiply_nets(a, b), "product")


def dot(f: Function, g: Function) -> Result:
    """The scalar function sum_k f_k g_k."""
    a, b = _pair(f, g)
    _check_dims(a, b, f, g, allow_scalar=False)
    net = _multiply_nets(a, b)
    return _function(Net(net.degrees, net.knots, net.coeffs.sum(axis=-1, keepdims=True)), "dot")


# ---------------------------------------------------------------- derivatives

def _derivative_axis(knots, p, coeffs):
    """Derivative coefficients Q_i = p (P_{i+1} - P_i) / (u_{i+p+1} - u_{i+1}) on the knots
    u_1 .. u_{m-1}, degree p - 1 (NURBS Book Eq. 3.8 / A3.3); basis functions of zero width
    (a knot of multiplicity p + 1) are dropped."""
    width = knots[p + 1:-1] - knots[1:-p - 1]
    keep = width > 0
    shape = (-1,) + (1,) * (coeffs.ndim - 1)
    diff = p * (coeffs[1:] - coeffs[:-1])[keep] / width[keep].reshape(shape)
    inner = knots[1:-1]
    drop = np.flatnonzero(~keep)
    return np.delete(inner, drop), diff


def derivative(f: Function, direction: int = 0) -> Result:
    """The derivative of f (d/du for direction 0, d/dv for 1) as a B-spline of degree p - 1;
    a degree-1 spline gives a piecewise constant, returned elevated to degree 1 (exact)."""
    net = knot_ops.clamp_net(_net(f))
    if direction not in range(len(net.degrees)):
        raise InputError(f"{f.name}: direction must be 0 or 1 (surfaces) / 0 (curves)")
    p = net.degrees[direction]
    net = knot_ops.apply_along(direction, net, _derivative_axis)
    net = knot_ops.with_degree(net, direction, p - 1)
    if p == 1:
        net = knot_ops.elevate_net(net, 1, direction)
    return _function(net, f"d{f.name}")


# ---------------------------------------------------------------- rational splines

def rational_parts(spline: BSplineCurve | BSplineSurface) -> tuple[Result, Result]:
    """(numerator, weight) of a (rational) curve or surface: the functions w P and w."""
    net = knot_ops.as_net(spline)
    hom = spline.homogeneous()
    numerator = Net(net.degrees, net.knots, hom[..., :-1])
    weight = Net(net.degrees, net.knots, hom[..., -1:])
    return _function(numerator, f"{spline.name} numerator"), _function(weight, f"{spline.name} w")


def rational_derivative(spline: BSplineCurve | BSplineSurface,
                        direction: int = 0) -> tuple[Result, Result]:
    """(numerator, denominator) of the derivative of a rational spline C = N / w:
    C' = (N' w - N w') / w^2 (quotient rule), both parts exact B-splines."""
    numer, weight = rational_parts(spline)
    top = subtract(multiply(derivative(numer, direction), weight),
                   multiply(numer, derivative(weight, direction)))
    return top, multiply(weight, weight)


# ---------------------------------------------------------------- composition

CROSSING_RESOLUTION = 1e-12  # crossings of a knot line this near (of the curve's piece length)
# to a break or to each other are one break
POSITIVE_WEIGHT_ROUNDS = 20  # halvings of a piece whose composed weights are not all positive


def _knot_line_crossings(pieces, breaks, lines, axis):
    """Parameters inside the curve's Bezier pieces (homogeneous (nb, k + 1, 3): u w, v w, w)
    where its coordinate `axis` crosses one of the values `lines`: the real roots in (0, 1) of
    the Bernstein polynomial x w - line w of each piece whose coefficients take both signs (a
    polynomial keeps the sign of all its Bernstein coefficients: the convex hull property;
    a curve touching a line without crossing it needs no break). Roots by the companion matrix
    (numpy.roots) of the power form (bezier.bernstein_to_power): one call per candidate piece
    and line, the rare pieces near a knot line only."""
    if not len(lines):
        return np.empty(0)
    values = (pieces[:, :, axis, None] - lines[None, None, :] * pieces[:, :, 2, None])
    candidates = np.argwhere((values.min(axis=1) < 0) & (values.max(axis=1) > 0))
    to_power = bezier.bernstein_to_power(pieces.shape[1] - 1)
    found = []
    for piece, line in candidates:
        roots = np.roots((to_power @ values[piece, :, line])[::-1])
        real = roots.real[np.abs(roots.imag) <= 1e-9]
        real = real[(real > CROSSING_RESOLUTION) & (real < 1 - CROSSING_RESOLUTION)]
        found.append(breaks[piece] + (breaks[piece + 1] - breaks[piece]) * real)
    return np.concatenate(found) if found else np.empty(0)


def _bernstein_terms(numerator, weight, degree):
    """C(d, i) s^i (w - s)^(d - i) for i = 0 .. d as Bezier coefficients (Bernstein axis
    first): the homogeneous Bernstein basis of degree d at s = numerator / weight, by the
    recurrence B_i^d = (w - s) B_i^(d-1) + s B_(i-1)^(d-1) (NURBS Book Eq. 1.7, homogeneous),
    each step two Bezier products (bezier.product, the short factor first: its loop runs over
    that factor's k + 1 coefficients); numerator and weight (k + 1, m) -> (k d + 1, m, d + 1)."""
    rest = (weight - numerator)[..., None]
    numerator = numerator[..., None]
    terms = np.ones((1,) + numerator.shape[1:])
    for _ in range(degree):
        low, high = bezier.product(rest, terms), bezier.product(numerator, terms)
        zeros = np.zeros(low.shape[:-1] + (1,))
        terms = np.concatenate([low, zeros], axis=-1) + np.concatenate([zeros, high], axis=-1)
    return terms


def _composed_pieces(pieces, patches, u_breaks, v_breaks):
    """The surface's homogeneous Bezier patches (nbu, nbv, p + 1, q + 1, 4) along the curve's
    homogeneous pieces (m, k + 1, 3), each piece inside one patch: (m, k (p + q) + 1, 4).
    With s, r the piece's coordinates mapped onto its patch's [0, 1]^2 (homogeneous: s w,
    r w, w), S(c(t)) w^(p + q) = sum_ij P^w_ij C(p, i) (s w)^i (w - s w)^(p - i) C(q, j)
    (r w)^j (w - r w)^(q - j): the Bernstein basis in homogeneous form, whose w^(p + q)
    cancels in the rational quotient (DeRose, Goldman, Hagen, Mann: Functional composition
    algorithms via blossoming, ACM TOG 12(2), 1993, Sec. 2 for the polynomial case)."""
    p, q = patches.shape[2] - 1, patches.shape[3] - 1
    middle = bezier.evaluate(np.moveaxis(pieces, 1, 0), [0.5])[0]
    uv = middle[:, :2] / middle[:, 2:]
    iu = np.clip(np.searchsorted(u_breaks, uv[:, 0], "right") - 1, 0, len(u_breaks) - 2)
    iv = np.clip(np.searchsorted(v_breaks, uv[:, 1], "right") - 1, 0, len(v_breaks) - 2)
    weight = pieces[:, :, 2].T
    s = (pieces[:, :, 0].T - u_breaks[iu] * weight) / (u_breaks[iu + 1] - u_breaks[iu])
    r = (pieces[:, :, 1].T - v_breaks[iv] * weight) / (v_breaks[iv + 1] - v_breaks[iv])
    u_terms, v_terms = _bernstein_terms(s, weight, p), _bernstein_terms(r, weight, q)
    terms = bezier.product(u_terms[..., :, None], v_terms[..., None, :])
    return np.einsum("nmij,mijc->mnc", terms, patches[iu, iv])


def compose(curve: BSplineCurve, surface: TensorSpline, name: str = "composed") -> BSplineCurve:
    """S(c(t)), the surface along a 2-D curve c(t) = (u(t), v(t)) of its domain, as one exact
    B-spline curve on the curve's own parameter (rational when either is; degree k (p + q) for
    a degree-k curve on a degree-(p, q) surface). The curve is cut into Bezier pieces at its
    knots and where it crosses the surface's knot lines (_knot_line_crossings: roots to
    rounding), each piece composed with the patch it lies in (_composed_pieces), the pieces
    joined C0 (each break of multiplicity k (p + q)). A rational surface's composed weights
    are positive functions whose Bezier coefficients need not be: a piece with a coefficient
    not positive is halved until they are (a piece's control polygon converges to it)."""
    if curve.dim != 2:
        raise InputError(f"{curve.name}: composition takes a 2-D curve in the surface's (u, v), "
                         f"got {curve.dim}-D points")
    if not isinstance(surface, TensorSpline):
        raise InputError(f"compose: expected a surface, got {type(surface).__name__}")
    curve_net = knot_ops.clamp_net(Net((curve.degree,), (curve.knots,), curve.homogeneous()))
    surface_net = Net(tuple(surface.degree), tuple(surface.knots), surface.homogeneous())
    patches, (u_breaks, v_breaks) = knot_ops.bezier_net(surface_net)
    pieces, (breaks,) = knot_ops.bezier_net(curve_net)
    crossings = np.concatenate([_knot_line_crossings(pieces, breaks, lines[1:-1], axis)
                                for axis, lines in enumerate((u_breaks, v_breaks))])
    extra = np.sort(crossings)
    for _ in range(POSITIVE_WEIGHT_ROUNDS + 1):
        if len(extra):  # crossings this near one another or a break are one break
            keep = np.diff(np.r_[breaks[0], extra]) > CROSSING_RESOLUTION * np.ptp(breaks)
            extra = extra[keep]
        pieces, (breaks,) = knot_ops.bezier_net(curve_net, [extra])
        composed = _composed_pieces(pieces, patches, u_breaks, v_breaks)
        bad = np.flatnonzero((composed[..., -1] <= 0).any(axis=1))
        if not len(bad):
            break
        extra = np.sort(np.r_[extra, 0.5 * (breaks[bad] + breaks[bad + 1])])
    else:
        raise InputError(f"{curve.name}: its composition with {surface.name} has weights that "
                         "are not positive (the curve leaves the surface's domain?)")
    degree = composed.shape[1] - 1
    # C0 joins: each piece's first point is the previous piece's last (the same point)
    hom = np.concatenate([composed[0], composed[1:, 1:].reshape(-1, composed.shape[2])])
    knots = np.r_[np.repeat(breaks[0], degree + 1), np.repeat(breaks[1:-1], degree),
                  np.repeat(breaks[-1], degree + 1)]
    rational = curve.rational or surface.rational
    weights = hom[:, -1] if rational else None
    return BSplineCurve(degree, knots, hom[:, :-1] / hom[:, -1:], weights, name)
