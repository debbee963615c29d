"""The canonical parameter frame of one surface: s runs across the common boundary (s = 0 on it,
into the surface), t along it, the same way on both surfaces; the exact offset and its s, t
derivatives there; and a fitted net mapped back onto the source's own parameters
(native_surface).
Paper: Satoh et al., Sec. 3.2. Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...splines.bspline import BSplineSurface
from ..fitting import net_surface, offset_derivatives, offset_points
from ...splines.types import ArrayLike, ControlPoints, Parameters, Points


@dataclass
class Frame:
    """The canonical (s, t) frame of one surface: s = 0 on the common boundary, t along it
    (the same way on both surfaces). cross_axis: the native parameter s stands for (0: u)."""
    surface: BSplineSurface
    distance: float
    cross_axis: int
    s_range: tuple
    t_range: tuple

    def native(self, s: ArrayLike, t: ArrayLike) -> tuple[Parameters, Parameters]:
        (s0, s1), (t0, t1) = self.s_range, self.t_range
        cross_value = s0 + np.asarray(s, dtype=float) * (s1 - s0)
        run_value = t0 + np.asarray(t, dtype=float) * (t1 - t0)
        return (cross_value, run_value) if self.cross_axis == 0 else (run_value, cross_value)

    def canonical(self, u: ArrayLike, v: ArrayLike) -> tuple[Parameters, Parameters]:
        """The canonical (s, t) of native parameters (the inverse of `native`)."""
        (s0, s1), (t0, t1) = self.s_range, self.t_range
        cross_value, run_value = (u, v) if self.cross_axis == 0 else (v, u)
        return ((np.asarray(cross_value, dtype=float) - s0) / (s1 - s0),
                (np.asarray(run_value, dtype=float) - t0) / (t1 - t0))

    def points_grid(self, s: Parameters, t: Parameters) -> Points:
        """Exact offset points on the grid s x t (canonical): (len(s), len(t), 3), by the
        source's grid evaluation (matrix products)."""
        u, v = self.native(s, t)
        points = offset_points(self.surface, self.distance, u, v, grid=True)
        return points if self.cross_axis == 0 else points.transpose(1, 0, 2)

    def offset(self, s: ArrayLike, t: ArrayLike) -> tuple[Points, Points, Points]:
        """Exact offset points and their s, t derivatives at canonical parameters."""
        s, t = np.broadcast_arrays(np.asarray(s, float).ravel(), np.asarray(t, float).ravel())
        u, v = self.native(s, t)
        point, o_u, o_v = offset_derivatives(self.surface, self.distance, u, v,
                                             twist=False, nudge_poles=False)
        o_cross, o_run = (o_u, o_v) if self.cross_axis == 0 else (o_v, o_u)
        return (point, o_cross * (self.s_range[1] - self.s_range[0]),
                o_run * (self.t_range[1] - self.t_range[0]))


def frame_of(surface: BSplineSurface, distance: float, edge: tuple[int, int],
             reverse: bool) -> Frame:
    direction, side = edge
    dom = surface.domain
    s_range = (dom[direction][side], dom[direction][1 - side])
    t_range = tuple(dom[1 - direction][::-1]) if reverse else tuple(dom[1 - direction])
    return Frame(surface, distance, direction, s_range, t_range)


def native_surface(frame: Frame, net: ControlPoints, s_breaks: Parameters, t_breaks: Parameters,
                   name: str, meta: dict | None) -> BSplineSurface:
    """The C1 bicubic B-spline (interior knots of multiplicity 2) in the source's own parameters:
    canonical (s, t) mapped back onto (u, v), flipped where s or t runs against them."""
    canonical = net_surface(net, s_breaks, t_breaks, multiplicity=2)
    points = canonical.points
    ks, kt = canonical.knots
    (s0, s1), (t0, t1) = frame.s_range, frame.t_range
    ks, kt = s0 + ks * (s1 - s0), t0 + kt * (t1 - t0)
    if s1 < s0:
        points, ks = points[::-1], ks[::-1]
    if t1 < t0:
        points, kt = points[:, ::-1], kt[::-1]
    knots = (ks, kt)
    if frame.cross_axis == 1:
        points, knots = points.transpose(1, 0, 2), (kt, ks)
    return BSplineSurface((3, 3), knots, np.ascontiguousarray(points), name=name, meta=meta)
