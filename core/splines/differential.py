"""Differential geometry of a surface from its exact derivatives: normals, fundamental forms,
curvatures. Works on the derivative arrays of BSplineSurface.derivatives (any leading shape);
geometric, so 3-D only: derivatives of another dimension are refused (ValueError).
"""
from __future__ import annotations

import numpy as np

from .types import ArrayLike, Derivatives, Mask, Points, Rectangle, Values

DEGENERATE_SINE = 1e-10  # |S_u x S_v| below this fraction of |S_u||S_v| + scale^2: degenerate
SINGULAR_METRIC = 1e-14  # EG - F^2 below this fraction of max(E, G)^2: singular parameters


def cross(a: Points, b: Points) -> Points:
    """a x b over the last axis, per coordinate (faster than np.cross on large strided arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def norm(a: Points) -> Values:
    return np.sqrt(a[..., 0] ** 2 + a[..., 1] ** 2 + a[..., 2] ** 2)


def balance(a: Points, b: Points, c: Points) -> tuple[Values, Values]:
    """Satoh et al. Eq. 3.11: (alpha, gamma) with alpha a + b + gamma c = 0 for coplanar a, b,
    c (the balance of three coplanar vectors; least squares if they are not quite coplanar):
    crossed with c and a, alpha = (b x c).(c x a) / |c x a|^2, gamma = (a x b).(c x a) /
    |c x a|^2 (0, 0 where c x a vanishes)."""
    ca = cross(c, a)
    den = np.einsum("...i,...i->...", ca, ca)
    den = np.where(den > 0, den, 1.0)
    return (np.einsum("...i,...i->...", cross(b, c), ca) / den,
            np.einsum("...i,...i->...", cross(a, b), ca) / den)


def _require_3d(ders, what):
    """Normals and curvatures exist for surfaces in 3-D only (a k-D TensorSpline has none)."""
    if np.shape(ders)[-1] != 3:
        raise ValueError(f"{what} need the derivatives of a surface in 3-D, got "
                         f"{np.shape(ders)[-1]}-D points")


def inward_sides(u: ArrayLike, v: ArrayLike, domain: Rectangle) -> tuple[Values, Values]:
    """(s_u, s_v) of unit_normals: +1 where (u, v) lies in the lower half of the domain's
    parameter range (the surface lies at larger u, v), -1 in the upper half."""
    (u0, u1), (v0, v1) = domain
    return (np.where(np.asarray(u) < 0.5 * (u0 + u1), 1.0, -1.0),
            np.where(np.asarray(v) < 0.5 * (v0 + v1), 1.0, -1.0))


def unit_normals(ders: Derivatives, scale: float | None = None,
                 inward: tuple[ArrayLike, ArrayLike] = (1.0, 1.0)) -> tuple[Points, Mask]:
    """Unit normals (S_u x S_v)/|S_u x S_v| and a mask of the points where it is undefined.

    ders: derivatives up to order >= 1; with order 2, collapsed edges and poles get the limit
    normal. Where S_v vanishes along an edge u = u* (a row of control points at one point),
    S_v ~ s_u h S_uv a step h into the surface, so the normal tends to s_u (S_u x S_uv); where
    S_u vanishes, to s_v (S_uv x S_v). inward = (s_u, s_v): +1 where the surface lies at larger
    u (v), -1 at the far end; arrays broadcasting against the points (see
    BSplineSurface.normals, which fills them in). Undefined normals are (0, 0, 1), flagged True.
    """
    _require_3d(ders, "unit normals")
    su, sv = ders[1, 0], ders[0, 1]
    if scale is None:
        scale = np.sqrt(max(float(np.max(_dot(su, su), initial=0.0)),
                            float(np.max(_dot(sv, sv), initial=0.0)), 1e-300))
    threshold2 = (DEGENERATE_SINE * scale * scale) ** 2
    normal = cross(su, sv)
    length2 = _dot(normal, normal)
    tiny = length2 <= threshold2
    if ders.shape[0] > 2 and np.any(tiny):
        shape = tiny.shape
        side_u = np.broadcast_to(inward[0], shape)[tiny][:, None]
        side_v = np.broadcast_to(inward[1], shape)[tiny][:, None]
        suv = ders[1, 1][tiny]
        normal[tiny] = side_u * cross(su[tiny], suv) + side_v * cross(suv, sv[tiny])
        length2[tiny] = _dot(normal[tiny], normal[tiny])
    degenerate = length2 <= threshold2
    if np.any(degenerate):
        length2[degenerate] = 1.0
        normal[degenerate] = (0.0, 0.0, 1.0)
    normal /= np.sqrt(length2)[..., None]
    return normal, degenerate


def normal_derivatives(ders: Derivatives) -> tuple[Points, Points, Points]:
    """(N, N_u, N_v): the unit normal N = n / |n|, n = S_u x S_v, and its derivatives from
    order-2 derivatives (3, 3, m, 3): n_u = S_uu x S_v + S_u x S_uv, n_v = S_uv x S_v + S_u x S_vv,
    N_x = (n_x - (N . n_x) N) / |n| (the derivative of a unit vector; equal to -W S_x, W the
    shape operator, by Weingarten's equations). Regular points only (|n| > 0)."""
    _require_3d(ders, "normal derivatives")
    su, sv = ders[1, 0], ders[0, 1]
    n = cross(su, sv)
    length = norm(n)[..., None]
    unit = n / length
    rates = [(n_x - _dot(unit, n_x)[..., None] * unit) / length
             for n_x in (cross(ders[2, 0], sv) + cross(su, ders[1, 1]),
                         cross(ders[1, 1], sv) + cross(su, ders[0, 2]))]
    return unit, rates[0], rates[1]


def fundamental_forms(
        ders: Derivatives, normals: Points | None = None
) -> tuple[tuple[Values, ...], tuple[Values, ...]]:
    """(E, F, G), (L, M, N): first and second fundamental forms. ders needs order >= 2."""
    _require_3d(ders, "fundamental forms")
    su, sv = ders[1, 0], ders[0, 1]
    if normals is None:
        normals, _ = unit_normals(ders)
    first = (_dot(su, su), _dot(su, sv),
             _dot(sv, sv))
    second = (_dot(ders[2, 0], normals),
              _dot(ders[1, 1], normals),
              _dot(ders[0, 2], normals))
    return first, second


def curvatures(ders: Derivatives,
               normals: Points | None = None) -> tuple[Values, Values, Values, Values]:
    """Gaussian K, mean H, principal kmin <= kmax, signed with respect to the unit normal.

    K = (LN - M^2)/(EG - F^2), H = (EN - 2FM + GL) / (2(EG - F^2)), k = H -+ sqrt(H^2 - K).
    Points with a singular parametrisation (EG - F^2 ~ 0: collapsed edges, poles) get 0: their
    curvature is the limit from inside (core.inspection.diagnostics.evaluate nudges them).
    """
    (e, f, g), (ell, m, n) = fundamental_forms(ders, normals)
    det = e * g - f * f
    # a singular parametrisation (collapsed edge, pole: EG - F^2 ~ 0 relative to the largest
    # |S_u|^2, |S_v|^2 here) has no curvature from these derivatives: 0, left to the caller
    scale = max(float(np.max(e, initial=0.0)), float(np.max(g, initial=0.0)), 1e-300)
    ok = det > SINGULAR_METRIC * scale * scale
    det = np.where(ok, det, 1.0)
    k_gauss = np.where(ok, (ell * n - m * m) / det, 0.0)
    k_mean = np.where(ok, (e * n - 2 * f * m + g * ell) / (2 * det), 0.0)
    root = np.sqrt(np.maximum(k_mean * k_mean - k_gauss, 0.0))
    return k_gauss, k_mean, k_mean - root, k_mean + root


def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
