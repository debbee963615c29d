"""The power form of a quadratic patch and what Bastl et al. derive from it: the coefficients
a_ij, a composed power form for sub-triangles, the D matrices of the reparameterisation and
the map (36) itself, the normal in power form, the parabolic polynomial and its lines.
Paper: Bastl et al., Eqs. 4, 8, 20-23 and 36. Notes: docs/methods/bastl.md.
"""
from collections.abc import Sequence
from functools import lru_cache
from math import factorial

import numpy as np

from ...splines.differential import cross
from ...splines.triangular import TriangularBezier, lattice_points
from ...splines.types import Array, ArrayLike, Matrix, Points, Values

PowerForm = dict[str, Points]  # a(u, v) = sum a_ij u^i v^j (Eq. 3): keys '20' ... '00', each (3,)
Line = Array  # a line alpha u + beta v + gamma = 0 of the (u, v) plane: (alpha, beta, gamma)

DEVELOPABLE_TOLERANCE = 1e-10  # relative size of the parabolic polynomial of a developable patch
LINE_RESIDUAL = 1e-6        # largest |P| on a root line near the domain, relative to max |P| there


def power_coefficients(patch: TriangularBezier) -> PowerForm:
    """a20, a11, a02, a10, a01, a00 of a(u, v) (Bastl Eq. 3) from the control points (Eq. 4);
    for a sub-patch made by _restricted, the parent's composed with the affine map (stored
    with the control points it belongs to)."""
    stored = patch.meta.get("_power_form")
    if stored is not None and np.array_equal(stored[0], patch.points):
        return dict(stored[1])
    p = {tuple(i): patch.points[n] for n, i in enumerate(patch.indices)}
    return {"20": p[2, 0, 0] - 2 * p[1, 0, 1] + p[0, 0, 2],
            "11": 2 * p[0, 0, 2] + 2 * p[1, 1, 0] - 2 * p[1, 0, 1] - 2 * p[0, 1, 1],
            "02": p[0, 0, 2] - 2 * p[0, 1, 1] + p[0, 2, 0],
            "10": 2 * p[1, 0, 1] - 2 * p[0, 0, 2],
            "01": 2 * p[0, 1, 1] - 2 * p[0, 0, 2],
            "00": p[0, 0, 2]}


def compose_power_form(a: PowerForm, triangle: ArrayLike) -> PowerForm:
    """Power form (Eq. 3) of b(s, t) = a(s T0 + t T1 + (1 - s - t) T2) from a's: the chain
    rule on the coefficients, no differences of control points. A sub-patch's own control
    points are its values rounded at the size of the patch's coordinates, and Eq. 4's second
    differences of a sub-triangle of width h lose about -2 log10(h) digits of a20, a11, a02
    (Blender's torus at 16 x 20, triangle 158: a corner sub-triangle of width 0.0014 next to a
    parabolic line, its base map (36) shifted by 6e-10 of the parameters, its corner
    uncovered); composed, every coefficient keeps its relative precision."""
    tri = np.asarray(triangle, float)
    c, e = tri[2]
    p, r = tri[0] - tri[2]
    q, w = tri[1] - tri[2]
    a20, a11, a02, a10, a01, a00 = (np.asarray(a[k], float)
                                    for k in ("20", "11", "02", "10", "01", "00"))
    au = 2 * a20 * c + a11 * e + a10       # a_u, a_v at T2
    av = a11 * c + 2 * a02 * e + a01
    return {"20": a20 * p * p + a11 * p * r + a02 * r * r,
            "11": 2 * a20 * p * q + a11 * (p * w + q * r) + 2 * a02 * r * w,
            "02": a20 * q * q + a11 * q * w + a02 * w * w,
            "10": au * p + av * r,
            "01": au * q + av * w,
            "00": a20 * c * c + a11 * c * e + a02 * e * e + a10 * c + a01 * e + a00}


def _restricted(patch, triangle, name=None):
    """patch.restrict(triangle) carrying its power form composed from the patch's
    (compose_power_form), which power_coefficients then reads."""
    sub = patch.restrict(triangle, name=name)
    sub.meta["_power_form"] = (sub.points.copy(),
                               compose_power_form(power_coefficients(patch), triangle))
    return sub


def d_matrices(a: PowerForm) -> tuple[Matrix, Matrix, Matrix]:
    """D, D^u, D^v (Bastl Eqs. 20-21): d_ij = |2a20_i a11_i; a11_j 2a02_j|,
    d^u_ij = |a11_i a10_i; 2a02_j a01_j|, d^v_ij = |a10_i 2a20_i; a01_j a11_j|."""
    a20, a11, a02, a10, a01 = (a[k] for k in ("20", "11", "02", "10", "01"))
    d = np.outer(2 * a20, 2 * a02) - np.outer(a11, a11)
    du = np.outer(a11, a01) - np.outer(a10, 2 * a02)
    dv = np.outer(a10, a11) - np.outer(2 * a20, a01)
    return d, du, dv


def reparameterisation(a: PowerForm, normal: Points) -> tuple[Values, Values]:
    """(u, v) of the point with normal `normal` (Bastl Eq. 23); rows of `normal` (N, 3)."""
    d, du, dv = d_matrices(a)
    n = np.atleast_2d(normal)
    den = np.einsum("ni,ij,nj->n", n, d, n)
    return (np.einsum("ni,ij,nj->n", n, du, n) / den, np.einsum("ni,ij,nj->n", n, dv, n) / den)


def _pmul(p, q):
    """Product of two power-form polynomials p[a, b] u^a v^b (any trailing shape)."""
    size = p.shape[0] + q.shape[0] - 1
    out = np.zeros((size, size) + np.broadcast_shapes(p.shape[2:], q.shape[2:]))
    for i, j in zip(*np.nonzero(np.any(p.reshape(p.shape[:2] + (-1,)) != 0, axis=-1))):
        out[i:i + q.shape[0], j:j + q.shape[1]] += p[i, j] * q
    return out


def normal_power_form(a: PowerForm) -> Array:
    """m = a_u x a_v (Eq. 5) in power form: n[i, j] the coefficient of u^i v^j (3, 3, 3)."""
    au, av = np.zeros((2, 2, 3)), np.zeros((2, 2, 3))
    au[1, 0], au[0, 1], au[0, 0] = 2 * a["20"], a["11"], a["10"]
    av[1, 0], av[0, 1], av[0, 0] = a["11"], 2 * a["02"], a["01"]
    n = np.zeros((3, 3, 3))
    for i, j in ((0, 0), (1, 0), (0, 1)):
        for k, ell in ((0, 0), (1, 0), (0, 1)):
            n[i + k, j + ell] += cross(au[i, j], av[k, ell])
    return n


def parabolic_polynomial(a: PowerForm) -> Array:
    """Numerator of (8), (n . a_uu)(n . a_vv) - (n . a_uv)^2 with n = a_u x a_v (Eqs. 5, 27),
    in power form P[i, j] u^i v^j: degree <= 3 (the quartic terms cancel). Normalised to
    max |coefficient| = 1 (zero if the patch is developable)."""
    n = normal_power_form(a)
    alpha, beta, gamma = n @ (2 * a["20"]), n @ a["11"], n @ (2 * a["02"])
    poly = _pmul(alpha, gamma) - _pmul(beta, beta)
    scale = (np.linalg.norm(n.reshape(-1, 3), axis=1).max() ** 2
             * max(np.linalg.norm(2 * a["20"]), np.linalg.norm(a["11"]),
                   np.linalg.norm(2 * a["02"])) ** 2)
    big = np.max(np.abs(poly))
    if scale == 0 or big <= DEVELOPABLE_TOLERANCE * scale:
        return np.zeros((4, 4))
    poly = poly / big
    i, j = np.indices(poly.shape)
    poly[i + j > 3] = 0.0  # the quartic part cancels (Section 2.2); drop its rounding
    return poly[:4, :4]


def _compose_linear(poly: Array, map_u: Sequence[float], map_v: Sequence[float]) -> Array:
    """poly(u, v) with u = map_u . (x, y, 1), v = map_v . (x, y, 1), in power form in (x, y)
    (size x size, the terms of degree >= size dropped): u^i = sum over p + q + r = i of
    i! / (p! q! r!) a^p b^q c^r x^p y^q (the multinomial theorem), likewise v^j, and the
    product's coefficients the 2-D convolution of the two, all at once."""
    size = poly.shape[0]
    i, j = np.indices(poly.shape)
    poly = np.where(i + j < size, poly, 0.0)    # the terms of degree >= size are dropped
    multinomial, p, q, r = _multinomial_table(size)
    def powers(c):
        a, b, c0 = (float(x) for x in c)
        return multinomial * np.power(a, p) * np.power(b, q) * np.power(c0, r)  # (i, p, q)
    pu, pv = powers(map_u), powers(map_v)
    # out[P, Q] = sum_ij poly[i, j] sum_{p + p' = P, q + q' = Q} pu[i, p, q] pv[j, p', q']
    weighted = np.einsum("ij,jrs->irs", poly, pv)                       # sum over j first
    # the 2-D convolution: every shift (x, y) of pu's x^x y^y by weighted's (r, s) at once,
    # each product summed into out[x + r, y + s] (np.bincount; the terms of degree >= size
    # left out)
    selected, target = _convolution_plan(size)
    products = np.einsum("ixy,irs->xyrs", pu, weighted).reshape(-1)[selected]
    return np.bincount(target, weights=products, minlength=size * size).reshape(size, size)


@lru_cache(maxsize=None)
def _convolution_plan(size: int) -> tuple[Array, Array]:
    """_compose_linear's products (x, y, r, s) that land inside the size x size result: their
    flat indices and the flat index (x + r) size + (y + s) each is added to (read-only)."""
    x, y, r, s = np.indices((size,) * 4).reshape(4, -1)
    keep = np.flatnonzero((x + y < size) & (x + r < size) & (y + s < size))
    target = (x + r) * size + (y + s)
    plan = keep, target[keep]
    for part in plan:
        part.flags.writeable = False
    return plan


@lru_cache(maxsize=None)
def _multinomial_table(size):
    """i! / (p! q! r!) with r = i - p - q (0 where p + q > i) and the exponents p, q, r, as
    (size, size, size) arrays over (i, p, q), read-only."""
    i, p, q = np.indices((size, size, size))
    r = i - p - q
    ok = r >= 0
    table = np.zeros((size, size, size))
    table[ok] = [factorial(a) / (factorial(b) * factorial(c) * factorial(d))
                 for a, b, c, d in zip(i[ok], p[ok], q[ok], r[ok])]
    r = np.where(ok, r, 0)
    for x in (table, p, q, r):
        x.flags.writeable = False
    return table, p, q, r


def parabolic_lines(poly: Array) -> list[Line]:
    """The real lines (alpha, beta, gamma), alpha u + beta v + gamma = 0 with unit (alpha, beta),
    into which the parabolic polynomial factors (Section 2.2: at most three, over C).

    In a rotated frame (x, y) where the top-degree form F has F(1, 0) != 0, F = F(1, 0)
    prod (x - rho_i y); for each real direction rho of multiplicity m, substituting
    x = r + rho y makes the coefficient of y^(k - m) a degree-m polynomial in r whose real roots
    are the lines x - rho y = r of that direction (_top_form_lines).

    Where the top-degree terms are tiny (1e-8 of the others: a line far away) they carry the
    rounding of the cancellation that made them, the directions rho are off by as much, and
    the coefficient of y^(k - m) picks up that error times the lower terms: Blender's torus as
    Blender stores it (float32, 4 x 4 grid), triangle 55, P = 1 + u + v + 1e-8 (v^2 - u^2),
    gave the line u + v = 0.55 across the domain, on which P is 1.5 (the patch was cut along
    it, 32 parts of its sub-triangles left out), and not u + v = -1 near which P vanishes. A
    line is kept only where P vanishes on it near the domain (_vanishes_on); when one is not,
    the lines of P without its terms above degree k - 1, k - 2 ... are tried too (those terms
    move its zero set near the domain by about their size), each kept where the whole P
    vanishes on it."""
    i, j = np.indices(poly.shape)
    degrees = [dd for dd in range(4) if np.any(np.abs(poly[i + j == dd]) > 1e-9)]
    if not degrees or max(degrees) == 0:
        return []
    lines = []
    scale = _lattice_scale(poly)
    for k in range(max(degrees), 0, -1):
        found = _top_form_lines(poly, k)
        held = [line for line in found if _vanishes_on(poly, line, scale=scale)]
        lines += [line for line in held
                  if not any(np.allclose(line, old, atol=1e-6) for old in lines)]
        if len(held) == len(found):
            break                      # every line of this degree's reading holds
    return lines


def _top_form_lines(poly: Array, k: int) -> list[Line]:
    """The lines of parabolic_lines' reading of P from its terms of degree k (its top form)
    down, without their check."""
    angles = np.linspace(0, np.pi, 64, endpoint=False)
    powers = np.arange(k + 1)
    top = (np.cos(angles)[:, None] ** powers * np.sin(angles)[:, None] ** (k - powers)) \
        @ poly[powers, k - powers]
    phi = angles[np.argmax(np.abs(top))]
    d, e = np.array([np.cos(phi), np.sin(phi)]), np.array([-np.sin(phi), np.cos(phi)])
    rotated = _compose_linear(poly, (d[0], e[0], 0.0), (d[1], e[1], 0.0))
    form = np.array([rotated[a, k - a] for a in range(k + 1)])
    roots = np.roots(form[::-1])
    lines = []
    used = np.zeros(len(roots), bool)
    for n, rho in enumerate(roots):
        if used[n] or abs(rho.imag) > 1e-6 * (1 + abs(rho)):
            continue
        group = (~used) & (np.abs(roots - rho.real) < 1e-4 * (1 + abs(rho)))
        used |= group
        m, rho = int(group.sum()), float(np.mean(roots[group].real))
        shifted = _compose_linear(rotated, (1.0, rho, 0.0), (0.0, 1.0, 0.0))
        coefficient = np.array([shifted[a, k - m] if a + k - m < 4 else 0.0
                                for a in range(m + 1)])
        for r0 in np.roots(coefficient[::-1]) if np.any(coefficient[1:]) else []:
            if abs(r0.imag) > 1e-6 * (1 + abs(r0)):
                continue
            normal = d - rho * e  # x - rho y = (d - rho e) . (u, v)
            length = np.linalg.norm(normal)
            line = np.array([normal[0], normal[1], -r0.real]) / length
            if not any(np.allclose(line, old, atol=1e-6) for old in lines):
                lines.append(line)
    return lines


def _lattice_scale(poly: Array) -> float:
    """max |P| on a lattice of the domain (8 steps): _vanishes_on's scale."""
    u, v = lattice_points(8)
    return float(np.max(np.abs(np.polynomial.polynomial.polyval2d(u, v, poly))))


def _vanishes_on(poly: Array, line: Line, reach: float = 1.5, samples: int = 13,
                 scale: float | None = None) -> bool:
    """Whether the polynomial P (power form P[i, j] u^i v^j) is 0 on the line (unit normal
    form) near the domain triangle: |P| at `samples` points within `reach` of the foot of the
    centroid's perpendicular (the domain lies within 0.75 of its centroid) at most
    LINE_RESIDUAL of max |P| on a lattice of the domain (scale: that maximum,
    _lattice_scale, when known)."""
    normal, offset = line[:2], line[2]
    centroid = np.array([1 / 3, 1 / 3])
    foot = centroid - (centroid @ normal + offset) * normal
    along = foot + np.linspace(-reach, reach, samples)[:, None] * np.array([-normal[1], normal[0]])
    if scale is None:
        scale = _lattice_scale(poly)
    residual = np.abs(np.polynomial.polynomial.polyval2d(along[:, 0], along[:, 1], poly))
    return bool(np.max(residual) <= LINE_RESIDUAL * scale)
