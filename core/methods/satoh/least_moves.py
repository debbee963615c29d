"""Control points moved as little as possible under linear constraints (the balance of three
coplanar vectors, Eq. 3.11, is core.splines.differential.balance). Used by Becker's C1
adjustments (becker) and the pair constraints (constraints).
Paper: Satoh et al., Appendix A (A.1-A.3). Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from collections.abc import Sequence
import numpy as np

from ..fitting import dot
from ...splines.types import ArrayLike, Points, Values


def least_move_point(originals: Sequence[Points], slopes: Sequence[ArrayLike],
                     offsets: Sequence[Points]) -> list[Points]:
    """Appendix A.1-A.2: points X_i = m_i x + c_i (m_i scalars, c_i points) moved as little as
    possible from P_i: d/dx sum |X_i - P_i|^2 = 0 gives x = sum m_i (P_i - c_i) / sum m_i^2.
    Returns the moved points X_i."""
    slopes = [np.asarray(m, dtype=float)[..., None] for m in slopes]
    top = sum(m * (p - c) for m, p, c in zip(slopes, originals, offsets))
    x = top / sum(m * m for m in slopes)
    return [m * x + c for m, c in zip(slopes, offsets)]


def least_move_scalar(originals: Sequence[Points], bases: Sequence[Points],
                      directions: Sequence[Points]) -> tuple[Values, list[Points]]:
    """Appendix A.3: points X_i = c_i + lam w_i (one unknown scalar lam) moved as little as
    possible: lam = sum w_i.(P_i - c_i) / sum |w_i|^2 (0 where every w_i vanishes)."""
    top = sum(dot(w, p - c) for w, p, c in zip(directions, originals, bases))
    bottom = sum(dot(w, w) for w in directions)
    lam = np.where(bottom > 0, top / np.where(bottom > 0, bottom, 1.0), 0.0)
    return lam, [c + lam[..., None] * w for c, w in zip(bases, directions)]


