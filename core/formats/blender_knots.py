"""Blender's NURBS knot modes, exactly as Blender builds and samples them (numpy only).

Blender keeps no knot vector for a NURBS spline, only a knot *mode* per direction
(order, endpoint, Bezier, cyclic flags); it rebuilds the knots whenever it evaluates. This module
rebuilds the very same vectors and the parameters Blender tessellates at, from Blender's source
(`source/blender/blenkernel/intern/curve.cc` for SURFACE objects: `calcknots`,
`nurb_check_valid`, `BKE_nurb_makeFaces`, `BKE_nurb_makeCurve`; `curve_nurbs.cc` for CURVE
objects, which Blender evaluates as geometry `Curves`: `calculate_knots`,
`check_valid_num_and_order`, `calculate_basis_cache`), checked against Blender itself by
tests/blender/test_convert.py.

A cyclic direction is evaluated by Blender on its control points wrapped by order - 1 (the
first order - 1 points repeated at the end); `wrap_indices` gives that unwrapped sequence, and
the knot vector returned for a cyclic direction already has the matching length
count + 2 * order - 1, so the unwrapped spline is an ordinary B-spline on [knots[p], knots[n]].
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..splines.types import ArrayLike, Indices, Interval, Knots, Parameters

MIN_ORDER = 2    # RNA range of order_u / order_v
MAX_ORDER = 64
# the first Blender version whose CURVE objects sample NURBS splines per knot span
CURVES_SAMPLING_SINCE = (5, 0, 0)


@dataclass(frozen=True)
class KnotMode:
    """One direction of a Blender NURBS spline: its point count and knot flags."""

    count: int
    order: int
    endpoint: bool = False
    bezier: bool = False
    cyclic: bool = False

    @property
    def degree(self) -> int:
        return self.order - 1

    @property
    def unwrapped_count(self) -> int:
        """Control points of the unwrapped spline: cyclic directions repeat order - 1 of them."""
        return self.count + (self.order - 1 if self.cyclic else 0)

    def problem(self, surface_axis: str | None = None, curve_object: bool = False) -> str | None:
        """Why Blender refuses to evaluate this direction, or None when it can.

        `nurb_check_valid` (curve.cc, SURFACE objects and `valid_message`): at least two
        points, no fewer points than the order, and in Bezier mode a cyclic direction needs
        count % (order - 1) == 0 while a non-cyclic, non-endpoint one needs count > order.
        CURVE objects are evaluated by `check_valid_num_and_order` (curve_nurbs.cc), which
        also asks count > order of a *cyclic* non-endpoint Bezier spline (only order 2 with 2
        points differs). surface_axis ("U" or "V") names the direction of a surface with more
        than one row, as Blender's messages do; the messages are Blender's `valid_message` texts.
        """
        if not MIN_ORDER <= self.order <= MAX_ORDER:
            return f"order {self.order} is outside Blender's range {MIN_ORDER}..{MAX_ORDER}"
        if self.count <= 1:
            return "At least two points required"
        if self.count < self.order:
            return "Must have more control points than Order"
        needed = 0
        if self.bezier and self.cyclic:
            remainder = self.count % (self.order - 1)
            needed = self.order - 1 - remainder if remainder else 0
        if not needed and self.bezier and not self.endpoint and self.count <= self.order \
                and (curve_object or not self.cyclic):
            needed = self.order + 1 - self.count
        if needed:
            return (f"{needed} more {surface_axis} row(s) needed for Bézier" if surface_axis
                    else f"{needed} more point(s) needed for Bézier")
        return None

    def knots(self) -> Knots:
        """The knot vector Blender builds (`calcknots`), length unwrapped_count + order.

        Integer knots stepping by 1. Inner knots repeat order - 1 times in Bezier mode, once
        otherwise; the first knot repeats order times with endpoint (order - 1 times after one
        extra leading knot when also cyclic), min(2, order - 1) times in Bezier mode, once
        otherwise; the last `tail` knots (order with endpoint, 2 * order - 1 when cyclic) repeat
        the spacing of the first ones, shifted to follow on.
        """
        order = self.order
        repeat_inner = order - 1 if self.bezier else 1
        if self.endpoint:
            head = order - 1 if self.cyclic else order
        else:
            head = min(2, repeat_inner) if self.bezier else 1
        tail = 2 * order - 1 if self.cyclic else (order if self.endpoint else 0)
        total = self.unwrapped_count + order
        offset = 1 if self.endpoint and self.cyclic else 0
        # The loop of calcknots writes `head` equal knots, then steps by 1 every repeat_inner
        # knots: body knot j is offset + (0 if j < head else (j - head) // repeat_inner + 1),
        # and the same formula one past the body gives the value `current` it ends on.
        body_length = total - tail
        j = np.arange(body_length - offset + 1)
        values = offset + np.where(j < head, 0, (j - head) // repeat_inner + 1)
        body = np.concatenate([np.zeros(offset), values[:-1]])
        current = values[-1]
        # The tail copies knots[i] + current for i < tail, reading knots it has itself written
        # when tail > body_length: knot k is body[k % body_length] + (k // body_length) * current.
        k = np.arange(total)
        return (body[k % body_length] + (k // body_length) * current).astype(float)

    def domain(self) -> Interval:
        """Parameter interval Blender evaluates: [knots[order - 1], knots[unwrapped_count]]."""
        knots = self.knots()
        return float(knots[self.order - 1]), float(knots[self.unwrapped_count])

    def wrap_indices(self) -> Indices:
        """Indices into the spline's own points of the unwrapped control points."""
        return np.arange(self.unwrapped_count) % self.count

    def surface_parameters(self, resolution: int) -> Parameters:
        """Where BKE_nurb_makeFaces samples this direction of a surface (count > 1 rows).

        count * resolution parameters, uniform over the domain, the end excluded when cyclic
        (step = length / samples) and included otherwise (step = length / (samples - 1)).
        """
        return self._uniform(self.count * resolution)

    def legacy_curve_parameters(self, resolution: int) -> Parameters:
        """Where BKE_nurb_makeCurve samples a one-row spline of a SURFACE object.

        resolution * segments parameters (segments = count, or count - 1 when open), uniform
        over the domain like the surface case.
        """
        segments = self.count if self.cyclic else self.count - 1
        return self._uniform(resolution * segments)

    def curve_parameters(self, resolution: int,
                         version: tuple[int, ...] = CURVES_SAMPLING_SINCE) -> Parameters:
        """Where Blender `version` samples a NURBS spline of a CURVE object.

        5.0 and newer (`calculate_basis_cache` of geometry Curves): `resolution` uniform steps
        in every non-empty knot span of the domain, each span's end excluded, plus the domain
        end when open. Before 5.0 (4.2, 4.5): the legacy curve code's sampling,
        legacy_curve_parameters (resolution * segments points over the whole domain).
        """
        if tuple(version) < CURVES_SAMPLING_SINCE:
            return self.legacy_curve_parameters(resolution)
        knots, n = self.knots(), self.unwrapped_count
        lo, hi = knots[self.degree:n], knots[self.degree + 1:n + 1]  # spans p .. n - 1
        lo, hi = lo[hi > lo], hi[hi > lo]
        steps = np.arange(resolution) / resolution
        params = (lo[:, None] + steps[None, :] * (hi - lo)[:, None]).ravel()
        if not self.cyclic:
            params = np.append(params, knots[n])
        return params

    def curve_drawing(self, resolution: int,
                      version: tuple[int, ...] = CURVES_SAMPLING_SINCE) -> str:
        """What Blender `version` draws for this (valid) spline of a CURVE object: 'curve' (its
        points at curve_parameters), or, before 5.0 only, 'polygon' for a cyclic spline at
        resolution 1 (one point per control point: the control points themselves) and 'point'
        where the legacy code takes a single sample of an open spline (2 points at resolution
        1: its step divides by zero, and the one point it makes is not on the curve)."""
        if tuple(version) >= CURVES_SAMPLING_SINCE:
            return "curve"
        if self.cyclic and resolution == 1:
            return "polygon"
        if len(self.legacy_curve_parameters(resolution)) == 1:
            return "point"
        return "curve"

    def _uniform(self, samples):
        start, end = self.domain()
        if samples <= 0:
            return np.zeros(0)
        step = (end - start) / (samples if self.cyclic else max(samples - 1, 1))
        return start + step * np.arange(samples)


def find_mode(knots: ArrayLike, degree: int, count: int, cyclic: bool, curve_object: bool = False,
              tolerance: float = 1e-9) -> tuple[KnotMode, float, float] | None:
    """The valid Blender knot mode whose vector equals `knots` up to an affine map, or None.

    knots: a complete vector of an unwrapped spline with `count` Blender points (cyclic: the
    spline has count + degree control points). Knots 0 and -1 never act on the domain (the
    Cox-de Boor recursion never reaches them there) and are ignored. Returns
    (mode, scale, shift) with knots[1:-1] == scale * mode.knots()[1:-1] + shift, scale > 0.
    """
    knots = np.asarray(knots, dtype=float)
    order = degree + 1
    if not MIN_ORDER <= order <= MAX_ORDER or count < 1:
        return None
    for endpoint in (True, False):
        for bezier in (False, True):
            mode = KnotMode(count, order, endpoint, bezier, cyclic)
            if mode.problem(curve_object=curve_object) is not None:
                continue
            ref = mode.knots()
            if len(ref) != len(knots):
                continue
            fit = _affine_fit(ref[1:-1], knots[1:-1], tolerance)
            if fit is not None:
                return (mode,) + fit
    return None


def fit_direction(knots: ArrayLike, degree: int, control: ArrayLike, axis: int = 0,
                  curve_object: bool = False,
                  tolerance: float = 1e-9) -> tuple[KnotMode, float, float] | None:
    """How Blender can hold one direction of a spline exactly: (mode, scale, shift) or None.

    control: the homogeneous control net (w * P, w) with this direction along `axis`. A
    cyclic mode is tried first when the last `degree` control points repeat the first ones
    (a periodic spline stored unwrapped); Blender then keeps count = n - degree points.
    """
    control = np.moveaxis(np.asarray(control, dtype=float), axis, 0)
    n = len(control)
    if _wraps(control, degree, tolerance):
        found = find_mode(knots, degree, n - degree, True, curve_object, tolerance)
        if found is not None:
            return found
    return find_mode(knots, degree, n, False, curve_object, tolerance)


def _wraps(control, degree, tolerance):
    n = len(control)
    if degree < 1 or n - degree < 2:
        return False
    scale = max(1.0, float(np.max(np.abs(control))))
    return bool(np.all(np.abs(control[n - degree:] - control[:degree]) <= tolerance * scale))


def _affine_fit(reference, target, tolerance):
    """(scale, shift) with target == scale * reference + shift within tolerance, scale > 0."""
    r_span = reference[-1] - reference[0]
    t_span = target[-1] - target[0]
    if r_span <= 0 or t_span <= 0:
        return None
    scale = t_span / r_span
    shift = target[0] - scale * reference[0]
    if np.max(np.abs(scale * reference + shift - target)) > tolerance * max(1.0, t_span):
        return None
    return float(scale), float(shift)
