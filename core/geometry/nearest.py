"""Nearest points (foot points) on a surface or on its exact offset O = S + d N: the one solver
of the engine (diagnostics' base parameters, fitting's error measures both ways, the quadratic
spline's distance and its adaptive grid, pair's profile error).

footpoints(surface, points, start, distance, settle, steps) -> parameters (m, 2) of the feet;
distances(...) -> (|foot - point| (m,), parameters). Surfaces: anything with `domain`, `kind`
and derivatives(u, v, order) (BSplineSurface, TriangularBezier, quadratic_spline.
SplineSurface), or a PerPoint family (one surface per point: pair's bicubic patches). Vectorised:
all points at once, only the unsettled ones iterated.
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from ..splines.differential import normal_derivatives, unit_normals
from ..splines.types import ArrayLike, Derivatives, Indices, Parameters, Points, Rectangle, Values

NEWTON_STEPS = 30         # iterations (quadratic convergence: far more than needed)
HALVINGS = 5              # step halvings while the squared distance grows
SEED_SAMPLES = 24         # per direction: seed grid where no start is given
SETTLE = 1e-14            # a step below this share of the parameter box: settled (parameters)
DISTANCE_SETTLE = 1e-9    # ... for a distance: the foot that far off changes it to second order
SEED_CHUNK = 2048         # points per chunk of the seed's brute force


class Surface(Protocol):
    """What the solver takes besides a PerPoint: a BSplineSurface, a TriangularBezier or a
    quadratic_spline.SplineSurface (the methods' layer, above this one), each with `kind`,
    `domain`, derivatives(u, v, order) and normals(u, v)."""
    kind: str


class PerPoint:
    """A family of surfaces, one per point, on one parameter box (pair's bicubic patches: each
    sample against its own patch): derivatives(index, u, v, order) -> (order + 1, order + 1,
    len(index), 3) of the surfaces of the points `index` at (u, v). Open, no seed grid (a
    start is needed), distance 0 only."""
    kind = "per_point"

    def __init__(self, derivatives: Callable[[Indices, Parameters, Parameters, int], Derivatives],
                 domain: Rectangle = ((0.0, 1.0), (0.0, 1.0))) -> None:
        self.derivatives_of = derivatives
        self.domain = domain


def _derivatives(surface, index, u, v, order):
    if isinstance(surface, PerPoint):
        return surface.derivatives_of(index, u, v, order)
    return surface.derivatives(u, v, order)


def offset_points(surface: Surface, distance: float, u: ArrayLike, v: ArrayLike,
                  grid: bool = False) -> Points:
    """O = S + d N at scattered (u, v) (or on the grid u x v), with the limit normal on
    collapsed edges (first derivatives only; the second ones just where the normal is
    degenerate)."""
    u, v = np.atleast_1d(np.asarray(u, dtype=float)), np.atleast_1d(np.asarray(v, dtype=float))
    # scattered points ask no grid keyword: triangular patches (exact pieces) take none
    ders = surface.derivatives(u, v, 1, grid=True) if grid else surface.derivatives(u, v, 1)
    return ders[0, 0] + distance * _normals(surface, u, v, ders, grid)


def _normals(surface, u, v, ders, grid=False):
    """Unit normals from derivatives at (u, v), the surface's own limit normal where S_u x S_v
    vanishes (its inward sides: a pole at the far end of the domain too)."""
    normals, degenerate = unit_normals(ders[:2, :2])
    if np.any(degenerate):
        iu, iv = np.nonzero(degenerate) if grid else (degenerate, degenerate)
        normals[degenerate] = surface.normals(u[iu], v[iv])[0]
    return normals


def _points(surface, index, u, v, distance):
    """S + d N (S when d = 0) of the points `index` at (u, v)."""
    if distance == 0.0:
        return _derivatives(surface, index, u, v, 0)[0, 0]
    return offset_points(surface, distance, u, v)


def footpoints(surface: Surface | PerPoint, points: ArrayLike, start: ArrayLike | None = None,
               distance: float = 0.0, settle: float = SETTLE,
               steps: int = NEWTON_STEPS) -> Parameters:
    """Parameters (u, v) (m, 2) of the closest points of `surface` to `points` (m, 3); with a
    distance d, of the closest points of its exact offset O = S + d N instead (the base points
    the points of an offset come from: beyond a fold, d kappa >= 1, the closest point of the
    base is not that one: a torus offset past its tube radius lies across the tube).

    Seeds: `start` (m, 2), else the nearest point of a SEED_SAMPLES^2 grid of S (of O). Then
    Newton on f = |S - P|^2 / 2: grad = ((S - P).S_u, (S - P).S_v), Hessian = first
    fundamental form + ((S - P).S_uu, (S - P).S_uv, (S - P).S_vv), Gauss-Newton (the first
    fundamental form alone) where that is not positive definite; for O Gauss-Newton on
    |O - P|^2 / 2 with the Jacobian (S_u + d N_u, S_v + d N_v) (differential.
    normal_derivatives). Safeguards: both systems slightly damped (a fold or a pole makes them
    singular); a step halved (HALVINGS times) while f grows and taken only where f does not
    grow, so f never exceeds the start's: the foot returned is the best point met; parameters
    clamped to the domain (the triangle for a triangular patch), wrapped round in a closed
    direction (a seam). At most `steps` iterations; a point whose step is no more than
    `settle` of the parameter box (across a seam the shorter way), or that no halving
    improves, is settled and no longer iterated. Gauss-Newton converges at the rate |O - P| /
    O's radius of curvature: meant for points near O (a measure's samples within some
    tolerance of it), or started close to the foot."""
    points = np.asarray(points, float)
    distance = float(distance)
    lo, hi = parameter_box(surface)
    closed = closed_directions(surface)
    uv = _seed(surface, points, lo, hi, distance) if start is None else np.array(start, float)
    active = np.arange(len(points))
    for _ in range(steps):
        if len(active) == 0:
            break
        ders = _derivatives(surface, active, uv[active, 0], uv[active, 1], 2)
        if distance == 0.0:
            diff = ders[0, 0] - points[active]
            step = _newton_step(ders, diff)
        else:
            diff, step = _offset_step(surface, uv[active], ders, points[active], distance)
        f_old = _dot(diff, diff)
        trial = np.empty((len(active), 2))
        worse = np.ones(len(active), dtype=bool)
        for halving in range(HALVINGS + 1):  # only the points whose trial made f grow are
            # tried again, unless their step is already below `settle` (rounding: settled)
            again = np.flatnonzero(worse if not halving else worse & (
                np.max(np.abs(step) / (hi - lo), axis=1) > settle))
            if len(again) == 0:
                break
            if halving:
                step[again] *= 0.5
            trial[again] = _clamp(surface, uv[active[again]] - step[again], lo, hi, closed)
            moved = _points(surface, active[again], trial[again, 0], trial[again, 1],
                            distance) - points[active[again]]
            worse[again] = _dot(moved, moved) > f_old[again]
        better = ~worse
        moved = np.abs(trial - uv[active])
        moved = np.where(np.array(closed), np.minimum(moved, (hi - lo) - moved), moved)  # a seam
        settled = np.all(moved <= settle * (hi - lo), axis=1) | worse
        uv[active[better]] = trial[better]
        active = active[~settled]
    return uv


def distances(surface: Surface | PerPoint, points: ArrayLike, start: ArrayLike | None,
              distance: float = 0.0, settle: float = DISTANCE_SETTLE,
              steps: int = NEWTON_STEPS) -> tuple[Values, Parameters]:
    """(distance (m,) from each point to its foot on S (on O = S + d N), the feet's
    parameters (m, 2)): footpoints from `start`, so never farther than the start's point (an
    upper bound of the nearest distance, exact at a local minimum)."""
    points = np.asarray(points, float)
    feet = footpoints(surface, points, start, distance, settle, steps)
    nearest = _points(surface, np.arange(len(points)), feet[:, 0], feet[:, 1], float(distance))
    return np.sqrt(_dot(nearest - points, nearest - points)), feet


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _offset_step(surface, uv, ders, points, distance):
    """(O - P, Gauss-Newton step) for |O - P|^2 / 2, O = S + d N: J = (S_u + d N_u, S_v + d N_v),
    step = (J^T J)^-1 J^T (O - P), slightly damped (a fold makes J^T J singular). Where the
    normal's derivatives are undefined (collapsed edges) J = (S_u, S_v)."""
    normals = _normals(surface, uv[:, 0], uv[:, 1], ders)
    with np.errstate(invalid="ignore", divide="ignore"):
        _, n_u, n_v = normal_derivatives(ders)
    diff = ders[0, 0] + distance * normals - points
    j_u = ders[1, 0] + distance * np.nan_to_num(n_u, nan=0.0, posinf=0.0, neginf=0.0)
    j_v = ders[0, 1] + distance * np.nan_to_num(n_v, nan=0.0, posinf=0.0, neginf=0.0)
    a, b, c = _dot(j_u, j_u), _dot(j_u, j_v), _dot(j_v, j_v)
    damping = 1e-10 * (a + c) + 1e-300
    return diff, _solve(a + damping, b, c + damping, _dot(diff, j_u), _dot(diff, j_v))


def _newton_step(ders, diff):
    """Newton's step for |S - P|^2 / 2 (Gauss-Newton where the Hessian is not positive
    definite), slightly damped."""
    su, sv = ders[1, 0], ders[0, 1]
    e, f, g = _dot(su, su), _dot(su, sv), _dot(sv, sv)
    a, b, c = e + _dot(diff, ders[2, 0]), f + _dot(diff, ders[1, 1]), g + _dot(diff, ders[0, 2])
    convex = (a > 0) & (a * c - b * b > 0)
    a, b, c = np.where(convex, a, e), np.where(convex, b, f), np.where(convex, c, g)
    damping = 1e-12 * (e + g) + 1e-300
    return _solve(a + damping, b, c + damping, _dot(diff, su), _dot(diff, sv))


def _solve(a, b, c, grad_u, grad_v):
    """The (m, 2) solutions of the symmetric 2 x 2 systems [[a, b], [b, c]] x = grad."""
    det = a * c - b * b
    return np.stack([(c * grad_u - b * grad_v) / det, (a * grad_v - b * grad_u) / det], axis=-1)


def parameter_box(surface: Surface | PerPoint) -> tuple[Parameters, Parameters]:
    """(lowest, highest) (u, v) of the surface's parameters: its domain, the unit square
    holding a triangular patch's triangle."""
    if surface.kind == "triangular_bezier":
        return np.zeros(2), np.ones(2)
    (u0, u1), (v0, v1) = surface.domain
    return np.array([u0, v0], float), np.array([u1, v1], float)


def closed_directions(surface: Surface | PerPoint, samples: int = 17) -> tuple[bool, bool]:
    """(closed in u, closed in v): the two opposite boundary curves coincide (a seam)."""
    if surface.kind in ("triangular_bezier", PerPoint.kind):
        return (False, False)
    (u0, u1), (v0, v1) = surface.domain
    t = np.linspace(0.0, 1.0, samples)
    size = float(np.linalg.norm(np.ptp(surface.points.reshape(-1, 3), axis=0))) + 1e-300
    closed = []
    for first, second in (((u0, v0 + t * (v1 - v0)), (u1, v0 + t * (v1 - v0))),
                          ((u0 + t * (u1 - u0), v0), (u0 + t * (u1 - u0), v1))):
        a = surface.evaluate(*np.broadcast_arrays(*first))
        b = surface.evaluate(*np.broadcast_arrays(*second))
        closed.append(bool(np.max(np.linalg.norm(a - b, axis=1)) <= 1e-12 * size))
    return tuple(closed)


def _clamp(surface, uv, lo, hi, closed=(False, False)):
    wrapped = lo + np.mod(uv - lo, hi - lo)
    uv = np.where(np.array(closed), wrapped, np.clip(uv, lo, hi))
    if surface.kind == "triangular_bezier":  # the domain triangle u, v >= 0, u + v <= 1
        excess = np.maximum(uv.sum(axis=1) - 1.0, 0.0)
        uv = np.clip(uv - 0.5 * excess[:, None], 0.0, 1.0)
    return uv


def _seed(surface, points, lo, hi, distance=0.0):
    """The nearest sample of a parameter grid to each point (chunked brute force), samples of
    S + d N (of S when d = 0). The grid holds the cell centres, off the boundary, where a pole
    would stop Newton (S_v = 0)."""
    if isinstance(surface, PerPoint):
        raise ValueError("footpoints on a PerPoint family need start parameters")
    s = (np.arange(SEED_SAMPLES) + 0.5) / SEED_SAMPLES
    grid = np.stack(np.meshgrid(s, s, indexing="ij"), axis=-1).reshape(-1, 2)
    if surface.kind == "triangular_bezier":
        grid = grid[grid.sum(axis=1) <= 1.0]
    grid = lo + grid * (hi - lo)
    samples = _points(surface, None, grid[:, 0], grid[:, 1], distance)
    best = np.empty(len(points), dtype=int)
    for first in range(0, len(points), SEED_CHUNK):
        chunk = points[first:first + SEED_CHUNK]
        d2 = _dot(chunk, chunk)[:, None] - 2 * chunk @ samples.T + _dot(samples, samples)[None]
        best[first:first + SEED_CHUNK] = np.argmin(d2, axis=1)
    return grid[best]
