"""Elber-Cohen offsets (core/methods/elber/elber.py): the paper's Fig. 1 table for the unit circle,
then the
cost of refining on the distance from the exact offset S + d N (issue 10) against the paper's
radial bound alone, and against OpenCASCADE, side by side, on a bumpy bicubic sheet (d 5 % and
1 % of the diagonal, tolerance 1e-4 of the diagonal), the torus R = 2, r = 0.5 at d = 0.2
(1e-4 of the diagonal) and the bottle's two surfaces (core.models.models.bottle, d = 1.5, tolerance
0.01 as in the demo):

- elber, default fit (both fits, the one meeting the tolerance with fewer points kept, as
  elber.offset_entities does), Alg. 2.1 on measure 'distance' (the tool) and on measure
  'radial' (the paper's radial bound alone, as before issue 10): control points, seconds of
  the refinement, their ratio (target: distance <= 1.5x radial), the certified distance and
  radial bounds of each;
- OpenCASCADE's GeomConvert_ApproxSurface of a Geom_OffsetSurface at the same tolerance, a
  few (continuity, max degree, max segments): poles, seconds, what it claims (IsDone,
  MaxError);
- for every result the error measured the same way: core.methods.fitting.offset_distances (the
  distance from the exact offset both ways, dense grid plus every knot, zoomed around its
  peaks, nearest-point refinement), OCCT's result converted back into a BSplineSurface.

OpenCASCADE comes from the `OCP` module (bench/requirements-bench.txt, installed by `make bench`
only); without it that part says so.
"""
import pathlib
import sys
import time

import numpy as np

from offset_inspector.core.methods import fitting
from offset_inspector.core.methods.elber import elber
from offset_inspector.core.models import models, primitives
from offset_inspector.core.splines import knot_ops
from offset_inspector.core.splines.bspline import BSplineSurface, bounding_box_diagonal

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_eval import bumpy_sheet  # noqa: E402

TARGET = 1.5  # issue 10: the distance refinement needs at most this many times the points
# (continuity, max degree, max segments) tried for GeomConvert_ApproxSurface
OCC_SETTINGS = (("C1", 5, 100), ("C1", 8, 1000), ("C2", 8, 100), ("C2", 14, 1000))


def fig1_table(d, tolerance=1e-4):
    """Alg. 2.1 with the paper's polygon transformation on the circle of radius 1."""
    circle = primitives.circle(1.0)
    problem = elber.Problem(circle, d, None, elber.curve_binormal(circle))
    steps = elber.refine(problem, tolerance, "polygon", measure="radial")
    t = np.linspace(0, 1, 100001)
    print(f"circle r = 1, d = {d}, tolerance {tolerance:g}, fit polygon, radial measure "
          "(the paper's):")
    print("  iter  control points  certified bound  sampled radius error  bound ratio")
    previous = None
    for step in steps:
        curve = elber._spline(problem, step.approx, "a", {})
        error = np.abs(np.linalg.norm(curve.evaluate(t)[:, :2], axis=1) - (1 - d)).max()
        bound = step.certificate.bound
        ratio = "" if previous is None else f"{bound / previous:.3f}"
        print(f"  {step.iteration:4d}  {step.control_points:14d}  {bound:15.3e}  "
              f"{error:20.3e}  {ratio}")
        previous = bound
    (default,) = elber.offset_entities([circle], d, tolerance, trim=False)
    print(f"  default fit ({default.meta['fit']}): {default.meta['control_points']} control "
          f"points, certified bound {default.meta['certified_bound']:.2e} "
          "(an offset circle is a circle with the same weights)")


# ---------------------------------------------------------------- elber, both measures

class Run:
    """One surface, one method or setting: its size, time, claims and measured error."""

    def __init__(self, label, points, seconds, measured, claims=""):
        self.label, self.points, self.seconds = label, points, seconds
        self.measured, self.claims = measured, claims


def elber_run(surface, d, tolerance, measure):
    """Alg. 2.1 on `measure` with the default fit (elber._offset_one's choice: interpolate
    first, then polygon up to the points interpolation needed, the better kept): the result
    as a BSplineSurface, the last step, the fit, the problem, seconds."""
    problem = elber.Problem(surface, float(d), None)
    start = time.perf_counter()
    runs = {}
    for fit in ("interpolate", "polygon"):
        met = [r[-1].control_points for r in runs.values() if r[-1].bound <= tolerance]
        runs[fit] = elber.refine(problem, tolerance, fit, measure=measure,
                                 max_points=min(met, default=None))
    fit = elber._best_run(runs, tolerance)
    seconds = time.perf_counter() - start
    last = runs[fit][-1]
    return elber._spline(problem, last.approx, surface.name, {}), last, fit, problem, seconds


def distance_bound(problem, step, fit):
    """(the distance bound of ||A - (S + d N)|| over all spans, whether some were only
    sampled) of a step: for the radial run, what its result certifies in the tool's
    measure."""
    approx, refined = elber.approximate(problem, step.knots, fit)
    errors, certified = elber.span_errors(problem, approx, refined,
                                          elber.certify(problem, approx, refined), "distance")
    return float(errors.max()), not certified.all()


def elber_runs(surface, d, tolerance):
    rows = {}
    for measure in ("distance", "radial"):
        result, last, fit, problem, seconds = elber_run(surface, d, tolerance, measure)
        if measure == "distance":
            dist, sampled = last.bound, not last.certified.all()
        else:
            dist, sampled = distance_bound(problem, last, fit)
        radial = last.certificate.bound
        claims = (f"{fit:11s} {dist:10.3e}{'s' if sampled else ' '} {radial:10.3e}"
                  f"{'' if last.bound <= tolerance else '  NOT REACHED (' + str(last.stop) + ')'}")
        measured = fitting.offset_distances(result, surface, d)
        rows[measure] = Run(f"elber {measure}", last.control_points, seconds, measured, claims)
    return rows


# ---------------------------------------------------------------- OpenCASCADE

def occ_surface(surface):
    """Our BSplineSurface as a Geom_BSplineSurface (clamped knots as values + multiplicities)."""
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt
    try:  # OCCT 7 names
        from OCP.TColgp import TColgp_Array2OfPnt
        from OCP.TColStd import (TColStd_Array1OfInteger, TColStd_Array1OfReal,
                                 TColStd_Array2OfReal)
    except ImportError:  # OCCT 8: NCollection templates in OCP.collections
        from OCP.collections import Array1_double as TColStd_Array1OfReal
        from OCP.collections import Array1_int as TColStd_Array1OfInteger
        from OCP.collections import Array2_double as TColStd_Array2OfReal
        from OCP.collections import Array2_gp_Pnt as TColgp_Array2OfPnt
    surface = knot_ops.clamp(surface)  # OCCT's non-periodic splines are clamped
    nu, nv = surface.shape
    poles, weights = TColgp_Array2OfPnt(1, nu, 1, nv), TColStd_Array2OfReal(1, nu, 1, nv)
    w = np.ones((nu, nv)) if surface.weights is None else surface.weights
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*map(float, surface.points[i, j])))
            weights.SetValue(i + 1, j + 1, float(w[i, j]))
    arrays = []
    for knots in surface.knots:
        values, counts = np.unique(knots, return_counts=True)
        k, m = TColStd_Array1OfReal(1, len(values)), TColStd_Array1OfInteger(1, len(values))
        for index, (value, count) in enumerate(zip(values, counts)):
            k.SetValue(index + 1, float(value))
            m.SetValue(index + 1, int(count))
        arrays.append((k, m))
    (uk, um), (vk, vm) = arrays
    return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, *surface.degree, False, False)


def from_occ(result, name="occ"):
    """A Geom_BSplineSurface as our BSplineSurface (poles, weights, knots with their
    multiplicities, degrees)."""
    nu, nv = result.NbUPoles(), result.NbVPoles()
    points = np.empty((nu, nv, 3))
    weights = np.ones((nu, nv))
    for i in range(nu):
        for j in range(nv):
            p = result.Pole(i + 1, j + 1)
            points[i, j] = p.X(), p.Y(), p.Z()
            weights[i, j] = result.Weight(i + 1, j + 1)
    rational = result.IsURational() or result.IsVRational()

    def knots(count, knot, multiplicity):
        return np.repeat([knot(k) for k in range(1, count + 1)],
                         [multiplicity(k) for k in range(1, count + 1)])
    uk = knots(result.NbUKnots(), result.UKnot, result.UMultiplicity)
    vk = knots(result.NbVKnots(), result.VKnot, result.VMultiplicity)
    return BSplineSurface((result.UDegree(), result.VDegree()), (uk, vk), points,
                          weights if rational else None, name=name)


def occ_runs(surface, d, tolerance):
    """One Run per OCC_SETTINGS (None where OCCT gives no result); a line when OCP is
    missing."""
    try:
        from OCP import GeomAbs
        from OCP.Geom import Geom_OffsetSurface
        from OCP.GeomConvert import GeomConvert_ApproxSurface
    except ImportError as err:
        return (f"  OpenCASCADE: not available ({err}); `make bench` installs "
                "bench/requirements-bench.txt (cadquery-ocp)")
    offset = Geom_OffsetSurface(occ_surface(surface), float(d))
    rows = []
    for continuity, degree, segments in OCC_SETTINGS:
        label = f"OCC {continuity} deg<={degree} {segments} seg"
        shape = getattr(GeomAbs, f"GeomAbs_{continuity}")
        start = time.perf_counter()
        approx = GeomConvert_ApproxSurface(offset, float(tolerance), shape, shape, degree,
                                           degree, segments, 1)
        seconds = time.perf_counter() - start
        if not approx.HasResult():
            rows.append(Run(label, 0, seconds, None, "no result"))
            continue
        result = approx.Surface()
        converted = from_occ(result)
        measured = fitting.offset_distances(converted, surface, d)
        claims = (f"{result.UDegree()}x{result.VDegree()} {result.NbUPoles()}x"
                  f"{result.NbVPoles()}, done={approx.IsDone()}, max error "
                  f"{approx.MaxError():.2e}")
        rows.append(Run(label, converted.shape[0] * converted.shape[1], seconds, measured,
                        claims))
    return rows


# ---------------------------------------------------------------- the table

def measured_columns(run, tolerance):
    if run.measured is None:
        return f"{'':>10s} {'':>10s} {'':>7s}"
    m = run.measured
    return (f"{m.max_to_offset:10.3e} {m.max_from_offset:10.3e} "
            f"{m.max_error / tolerance:7.2f}")


def surface_case(name, surface, d, tolerance, note):
    """The side-by-side table of one surface; the control points and seconds of both elber
    runs."""
    print(f"{name}: d = {d:.4g}, tolerance {tolerance:.4g} ({note})")
    elber_rows = elber_runs(surface, d, tolerance)
    occ = occ_runs(surface, d, tolerance)
    print(f"  {'':26s} {'points':>7s} {'seconds':>8s}   {'A -> O':>10s} {'O -> A':>10s} "
          f"{'max/tol':>7s}   elber: {'fit':11s} {'cert dist':>10s}  {'cert radial':>10s}")
    print(f"  {'':26s} {'':>7s} {'':>8s}   {'(measured)':>10s} {'(measured)':>10s} {'':>7s}"
          "   OCC: degrees, poles, IsDone, MaxError (its claims)")
    for run in elber_rows.values():
        print(f"  {run.label:26s} {run.points:7d} {run.seconds:8.2f}   "
              f"{measured_columns(run, tolerance)}       {run.claims}")
    distance, radial = elber_rows["distance"].points, elber_rows["radial"].points
    ratio = distance / radial
    print(f"  {'distance / radial':26s} {ratio:7.2f} "
          f"{elber_rows['distance'].seconds / elber_rows['radial'].seconds:8.2f}   "
          f"target <= {TARGET}x the control points: {'met' if ratio <= TARGET else 'MISSED'}")
    if isinstance(occ, str):
        print(occ)
    else:
        for run in occ:
            print(f"  {run.label:26s} {run.points:7d} {run.seconds:8.2f}   "
                  f"{measured_columns(run, tolerance)}   {run.claims}")
    return distance, radial, elber_rows["distance"].seconds, elber_rows["radial"].seconds


def cases():
    sheet = bumpy_sheet()
    diagonal = bounding_box_diagonal(sheet)
    yield ("bumpy bicubic sheet 12x12", sheet, 0.05 * diagonal, 1e-4 * diagonal,
           "d 5 %, tolerance 1e-4 of the diagonal")
    yield ("bumpy bicubic sheet 12x12", sheet, 0.01 * diagonal, 1e-4 * diagonal,
           "d 1 %, tolerance 1e-4 of the diagonal")
    torus = primitives.torus(2.0, 0.5)
    yield ("torus R = 2, r = 0.5 (rational)", torus, 0.2, 1e-4 * bounding_box_diagonal(torus),
           "1e-4 of the diagonal")
    for surface in models.bottle():
        yield (f"bottle {surface.name}", surface, 1.5, 0.01, "as in the demo")


def main():
    for d in (0.5, -0.6):
        fig1_table(d)
    print("Columns: measured = core.methods.fitting.offset_distances (A -> O, O -> A: the distance "
          "from the exact offset O = S + d N both ways, nearest points; max/tol = the larger "
          "/ tolerance); elber: seconds of Alg. 2.1 (both fits), cert dist = the certified "
          "distance bound ('s': partly sampled), cert radial = the paper's bound; OCC: "
          "seconds of GeomConvert_ApproxSurface, degrees, poles and what it claims.")
    summary = []
    for name, surface, d, tolerance, note in cases():
        summary.append((f"{name}, d = {d:.4g}",) + surface_case(name, surface, d, tolerance,
                                                                  note))
    bottle = [figures for label, *figures in summary if label.startswith("bottle")]
    if bottle:
        summary.append(("bottle, both surfaces",) + tuple(map(sum, zip(*bottle))))
    print(f"refined on the distance / on the radial bound: control points (target <= "
          f"{TARGET}x), seconds")
    for label, distance, radial, seconds, radial_seconds in summary:
        ratio = distance / radial
        print(f"  {label:40s} {distance:6d} / {radial:6d} = {ratio:.2f} "
              f"{'met   ' if ratio <= TARGET else 'MISSED'}   {seconds:6.2f} / "
              f"{radial_seconds:5.2f} s = {seconds / radial_seconds:5.2f}")


if __name__ == "__main__":
    main()
