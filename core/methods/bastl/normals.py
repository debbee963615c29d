"""The patch's normal a_u x a_v as a polynomial in (u, v), unit vectors, and the
parameterisation of the triangle's edges in the order of Eq. (38): what the covers and the
cones share.
Paper: Bastl et al., Algorithm 2 and Eq. 38. Notes: docs/methods/bastl.md.
"""
import numpy as np

from ...splines.differential import cross

def _normal_polynomial(a):
    """n = a_u x a_v (Eq. 5) as a function (u, v) -> (N, 3)."""
    def normal(u, v):
        u, v = np.asarray(u, float)[..., None], np.asarray(v, float)[..., None]
        au = 2 * a["20"] * u + a["11"] * v + a["10"]
        av = a["11"] * u + 2 * a["02"] * v + a["01"]
        return cross(au, av)
    return normal


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


EDGES = (lambda p: (0 * p, p), lambda p: (p, 0 * p), lambda p: (p, 1 - p))  # Eq. (38) order
