"""Embedded models built in code: the demo bottle (analytic shapes are in primitives.py).

bottle(): after Satoh et al.'s Fig. 7, a bottle about 80 units tall made of two bicubic
B-spline surfaces, a body and a shoulder narrowing to the neck. Both are sweeps of a
profile (r(u), z(u)) over a closed cross-section: row i of the control net is the section
scaled by r_i and lifted to z_i. The body's last row is the shoulder's first row (the common
boundary is the same curve), and the shoulder's second row continues the body's last leg
scaled by SHOULDER_TANGENT_RATIO: Q_1 - Q_0 = lam (P_n - P_{n-1}) column by column, so that
along the boundary S_u(shoulder) = alpha S_u(body) with alpha = lam (the end spans are equal)
and the two tangent planes coincide (G1) while the cross-boundary derivatives differ (not C1).
"""
from __future__ import annotations

import numpy as np

from ..splines.bspline import BSplineSurface
from ..splines.types import ControlPoints, Knots, Points

SECTION_POINTS = 8            # control points around a closed section
SHOULDER_TANGENT_RATIO = 1.5  # lam: shoulder's first leg / body's last leg

# Profiles (radius, height) of the control rows, bottom to top. The body starts on the axis
# (a collapsed row: the closed bottom) and ends on the common boundary at z = 50.
BODY_PROFILE = np.array([
    (0.0, 0.0), (8.0, 0.0), (14.0, 0.0), (15.5, 1.5),
    (15.5, 18.0), (15.8, 36.0), (16.0, 44.0), (15.5, 50.0)])
# The shoulder's second row is derived from the body (G1); these are its rows 2 and up.
SHOULDER_PROFILE_TAIL = np.array([
    (9.0, 65.0), (5.2, 68.5), (4.8, 74.0), (5.0, 78.0), (5.8, 79.2), (5.9, 80.0)])


def uniform_clamped_knots(count: int, degree: int = 3) -> Knots:
    """Clamped knot vector on [0, 1] with equally spaced inner knots."""
    inner = np.linspace(0.0, 1.0, count - degree + 1)[1:-1]
    return np.concatenate([np.zeros(degree + 1), inner, np.ones(degree + 1)])


def periodic_knots(distinct: int, degree: int = 3) -> Knots:
    """Uniform knots of a closed B-spline stored unwrapped (distinct + degree points), domain
    [0, 1]: knots (k - degree) / distinct for k = 0 .. distinct + 2 * degree."""
    return (np.arange(distinct + 2 * degree + 1) - degree) / distinct


def closed_circle_section(distinct: int = SECTION_POINTS, degree: int = 3) -> Points:
    """Control points of a closed uniform B-spline close to the unit circle, unwrapped.

    The points sit on a circle of radius 1 / c with c the radius a uniform cubic B-spline
    reaches at its knots, (4 + 2 cos(2 pi / n)) / 6, so the curve stays within 0.2 % of the
    unit circle. They run clockwise seen from +z, so that S_u x S_v points outwards when u
    climbs the profile.
    """
    angles = -2.0 * np.pi * np.arange(distinct) / distinct
    scale = 6.0 / (4.0 + 2.0 * np.cos(2.0 * np.pi / distinct))
    ring = scale * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.concatenate([ring, ring[:degree]])  # wrap degree points


def sweep(profile: Points, section: Points) -> ControlPoints:
    """Control net (rows, section points, 3): row i = section * r_i at height z_i."""
    radius, height = profile[:, 0], profile[:, 1]
    xy = radius[:, None, None] * section[None, :, :]
    z = np.broadcast_to(height[:, None, None], xy.shape[:2] + (1,))
    return np.concatenate([xy, z], axis=2)


def bottle() -> list[BSplineSurface]:
    """[body, shoulder]: two bicubic B-spline surfaces joining G1 (not C1) at z = 50."""
    section = closed_circle_section()
    v_knots = periodic_knots(SECTION_POINTS)
    body_net = sweep(BODY_PROFILE, section)
    boundary = body_net[-1]
    second = boundary + SHOULDER_TANGENT_RATIO * (body_net[-1] - body_net[-2])
    shoulder_net = np.concatenate(
        [boundary[None], second[None], sweep(SHOULDER_PROFILE_TAIL, section)])
    body = BSplineSurface((3, 3), (uniform_clamped_knots(len(body_net)), v_knots), body_net,
                          name="Body", meta={"source": ["bottle"]})
    shoulder = BSplineSurface((3, 3), (uniform_clamped_knots(len(shoulder_net)), v_knots),
                              shoulder_net, name="Shoulder", meta={"source": ["bottle"]})
    return [body, shoulder]

