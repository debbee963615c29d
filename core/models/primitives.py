"""Exact NURBS of analytic shapes: circles, and surfaces of revolution (sphere, cylinder, torus).

Shapes with known curvature and known offsets, for tests and demos. The full circle is the
standard 9-point rational quadratic (NURBS Book Ex. 7.2): corners of the square with weight
sqrt(2)/2; a surface of revolution is the tensor product of a profile (x, z) with that circle
(NURBS Book Section 8.5).
"""
from __future__ import annotations

import numpy as np

from ..splines.bspline import BSplineCurve, BSplineSurface
from ..splines.types import ArrayLike

_H = np.sqrt(0.5)
CIRCLE_KNOTS = np.array([0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], dtype=float)
CIRCLE_XY = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1],
                      [1, 0]], dtype=float)
CIRCLE_W = np.array([1, _H, 1, _H, 1, _H, 1, _H, 1])


def circle(radius: float = 1.0, center: ArrayLike = (0.0, 0.0, 0.0),
           name: str = "circle") -> BSplineCurve:
    """The full circle of the given radius in the plane z = center z, counter-clockwise."""
    pts = np.zeros((9, 3))
    pts[:, :2] = radius * CIRCLE_XY
    return BSplineCurve(2, CIRCLE_KNOTS, pts + np.asarray(center, float), CIRCLE_W, name=name)


def revolve(profile: BSplineCurve, name: str = "revolved") -> BSplineSurface:
    """Surface of revolution about the z axis of a profile curve in the xz plane (x = radius).

    u runs along the profile, v around the axis. Points P_ij = (x_i c_j, x_i s_j, z_i) with
    weights w_i * w_j. The normal S_u x S_v is the profile's tangent turned by -90 degrees in
    the xz plane: a profile running downwards (decreasing z) at x > 0 gets outward normals.
    """
    prof = profile.points
    wp = np.ones(profile.count) if profile.weights is None else profile.weights
    pts = np.empty((profile.count, 9, 3))
    pts[..., 0] = prof[:, None, 0] * CIRCLE_XY[None, :, 0]
    pts[..., 1] = prof[:, None, 0] * CIRCLE_XY[None, :, 1]
    pts[..., 2] = prof[:, None, 2]
    weights = wp[:, None] * CIRCLE_W[None, :]
    return BSplineSurface((profile.degree, 2), (profile.knots, CIRCLE_KNOTS), pts, weights,
                          name=name)


def sphere(radius: float = 1.0, name: str = "sphere") -> BSplineSurface:
    """The sphere about the origin, outward normals; poles (collapsed rows) at u = 0 (top)
    and u = 1 (bottom). The profile is the half circle from the north to the south pole."""
    xz = np.array([[0, 1], [1, 1], [1, 0], [1, -1], [0, -1]], dtype=float)
    pts = np.zeros((5, 3))
    pts[:, [0, 2]] = radius * xz
    profile = BSplineCurve(2, [0, 0, 0, 0.5, 0.5, 1, 1, 1], pts, [1, _H, 1, _H, 1], name=name)
    return revolve(profile, name=name)


def cylinder(radius: float = 1.0, height: float = 1.0, name: str = "cylinder") -> BSplineSurface:
    """The cylinder x^2 + y^2 = radius^2, 0 <= z <= height, outward normals; u runs down from
    z = height to z = 0, v around the axis."""
    pts = np.array([[radius, 0, height], [radius, 0, 0]], dtype=float)
    return revolve(BSplineCurve(1, [0, 0, 1, 1], pts, name=name), name=name)


def torus(major: float = 2.0, minor: float = 0.5, name: str = "torus") -> BSplineSurface:
    """The torus with tube radius `minor` about the circle of radius `major` in the xy plane.

    u runs once around the tube (from the outer equator downwards), v around the z axis;
    normals point out of the tube.
    """
    tube = np.zeros((9, 3))
    tube[:, 0] = major + minor * CIRCLE_XY[:, 0]
    tube[:, 2] = -minor * CIRCLE_XY[:, 1]
    return revolve(BSplineCurve(2, CIRCLE_KNOTS, tube, CIRCLE_W, name=name), name=name)
