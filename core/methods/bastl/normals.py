"""The patch's normal a_u x a_v as a polynomial in (u, v), unit vectors, and the
parameterisation of the triangle's edges in the order of Eq. (38): what the covers and the
cones share.
Paper: Bastl et al., Algorithm 2 and Eq. 38. Notes: docs/methods/bastl.md.
"""
import numpy as np


def _normal_polynomial(a):
    """n = a_u x a_v (Eq. 5) as a function (u, v) -> (..., 3), a_u = 2 a20 u + a11 v + a10,
    a_v = a11 u + 2 a02 v + a01: coordinate by coordinate on contiguous arrays (the same
    operations as on (N, 3) ones, without their strided columns)."""
    twice20, twice02 = 2 * a["20"], 2 * a["02"]

    def normal(u, v):
        u, v = np.asarray(u, float), np.asarray(v, float)
        au = [twice20[k] * u + a["11"][k] * v + a["10"][k] for k in range(3)]
        av = [a["11"][k] * u + twice02[k] * v + a["01"][k] for k in range(3)]
        out = np.empty(np.broadcast_shapes(u.shape, v.shape) + (3,))
        for k in range(3):      # (a_u x a_v)_k, cross's order of products
            i, j = (k + 1) % 3, (k + 2) % 3
            out[..., k] = au[i] * av[j] - au[j] * av[i]
        return out
    return normal


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


EDGES = (lambda p: (0 * p, p), lambda p: (p, 0 * p), lambda p: (p, 1 - p))  # Eq. (38) order
