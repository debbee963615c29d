"""Differential geometry of a surface from its exact derivatives: normals, fundamental forms,
curvatures. Works on the derivative arrays of BSplineSurface.derivatives (any leading shape).
"""
import numpy as np

DEGENERATE_SINE = 1e-10  # |S_u x S_v| below this fraction of |S_u||S_v| + scale^2: degenerate


def unit_normals(ders, scale=None):
    """Unit normals (S_u x S_v)/|S_u x S_v| and a mask of degenerate points.

    ders: derivatives up to order >= 1 (order 2 lets collapsed edges be handled). Where S_u or
    S_v vanishes (a collapsed boundary, a pole) the normal is the limit along the parameter
    line, d/dv or d/du of S_u x S_v: S_uv x S_v + S_u x S_uv. Points whose normal stays undefined
    get (0, 0, 1) and are flagged True in the mask.
    """
    su, sv = ders[1, 0], ders[0, 1]
    cross = np.cross(su, sv)
    length = np.linalg.norm(cross, axis=-1)
    if scale is None:
        scale = max(float(np.max(np.linalg.norm(su, axis=-1), initial=0.0)),
                    float(np.max(np.linalg.norm(sv, axis=-1), initial=0.0)), 1e-300)
    tiny = length <= DEGENERATE_SINE * scale * scale
    if np.any(tiny) and ders.shape[0] > 2:
        suv = ders[1, 1]
        limit = np.cross(suv, sv) + np.cross(su, suv)
        cross = np.where(tiny[..., None], limit, cross)
        length = np.linalg.norm(cross, axis=-1)
    degenerate = length <= DEGENERATE_SINE * scale * scale
    safe = np.where(degenerate, 1.0, length)
    normals = cross / safe[..., None]
    normals[degenerate] = (0.0, 0.0, 1.0)
    return normals, degenerate


def fundamental_forms(ders, normals=None):
    """(E, F, G), (L, M, N): first and second fundamental forms. ders needs order >= 2."""
    su, sv = ders[1, 0], ders[0, 1]
    if normals is None:
        normals, _ = unit_normals(ders)
    first = (np.einsum("...i,...i", su, su), np.einsum("...i,...i", su, sv),
             np.einsum("...i,...i", sv, sv))
    second = (np.einsum("...i,...i", ders[2, 0], normals),
              np.einsum("...i,...i", ders[1, 1], normals),
              np.einsum("...i,...i", ders[0, 2], normals))
    return first, second


def curvatures(ders, normals=None):
    """Gaussian K, mean H, principal kmin <= kmax, signed with respect to the unit normal.

    K = (LN - M^2)/(EG - F^2), H = (EN - 2FM + GL) / (2(EG - F^2)), k = H -+ sqrt(H^2 - K).
    Degenerate points (EG - F^2 = 0) get 0 and are left to the caller's degenerate mask.
    """
    (e, f, g), (l, m, n) = fundamental_forms(ders, normals)
    det = e * g - f * f
    ok = det > 0
    det = np.where(ok, det, 1.0)
    k_gauss = np.where(ok, (l * n - m * m) / det, 0.0)
    k_mean = np.where(ok, (e * n - 2 * f * m + g * l) / (2 * det), 0.0)
    root = np.sqrt(np.maximum(k_mean * k_mean - k_gauss, 0.0))
    return k_gauss, k_mean, k_mean - root, k_mean + root
