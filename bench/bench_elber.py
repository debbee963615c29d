"""Elber-Cohen offsets (core/elber.py): the paper's Fig. 1 table for the unit circle, then
control points and seconds for a bumpy bicubic sheet and a torus at 1e-4 of the diagonal with
both fits, against OpenCASCADE's GeomConvert_ApproxSurface of a Geom_OffsetSurface at the same
tolerance (its pole count, time and its REAL error against S + d N by dense sampling).

OpenCASCADE comes from the `OCP` module (bench/requirements-bench.txt, installed by `make bench`
only); without it that part says so.
"""
import pathlib
import sys
import time

import numpy as np

from offset_inspector.core import elber, primitives
from offset_inspector.core.bspline import bounding_box_diagonal

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_eval import bumpy_sheet  # noqa: E402

SAMPLES = 201  # per direction, for the sampled errors of surfaces
# (continuity, max degree, max segments) tried for GeomConvert_ApproxSurface
OCC_SETTINGS = (("C1", 5, 100), ("C1", 8, 1000), ("C2", 8, 100), ("C2", 14, 1000))


def exact_offset(surface, d, u, v):
    normals, degenerate, ders = surface.normals(u, v, grid=True)
    return ders[0, 0], ders[0, 0] + d * normals


def sampled_surface_errors(surface, d, evaluate):
    """(max distance from S + d N, max radial error | ||A - S|| - |d| |) on a dense grid."""
    (u0, u1), (v0, v1) = surface.domain
    u, v = np.linspace(u0, u1, SAMPLES), np.linspace(v0, v1, SAMPLES)
    points, offset = exact_offset(surface, d, u, v)
    approx = evaluate(u, v)
    radial = np.abs(np.linalg.norm(approx - points, axis=-1) - abs(d))
    return float(np.linalg.norm(approx - offset, axis=-1).max()), float(radial.max())


def fig1_table(d, tolerance=1e-4):
    """Alg. 2.1 with the paper's polygon transformation on the circle of radius 1."""
    circle = primitives.circle(1.0)
    problem = elber.Problem(circle, d, None, elber.curve_binormal(circle))
    steps = elber.refine(problem, tolerance, "polygon")
    t = np.linspace(0, 1, 100001)
    print(f"circle r = 1, d = {d}, tolerance {tolerance:g}, fit polygon (the paper's):")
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


def elber_rows(surface, d, tolerance):
    for fit in ("polygon", "interpolate"):
        start = time.perf_counter()
        (result,) = elber.offset_entities([surface], d, tolerance, fit=fit)
        seconds = time.perf_counter() - start
        distance, radial = sampled_surface_errors(
            surface, d, lambda u, v: result.evaluate(u, v, grid=True))
        meta = result.meta
        status = "ok" if meta["certified_bound"] <= tolerance else "NOT REACHED"
        certified = meta.get("certified_distance", float("nan"))
        print(f"  elber {fit:11s}: {meta['control_points']:6d} control points "
              f"{result.shape}, {seconds:6.2f} s, {meta['iterations']} iterations, certified "
              f"radial {meta['certified_bound']:.3e} ({status}), certified distance "
              f"{certified:.3e}; sampled: radial {radial:.3e}, "
              f"distance from S + dN {distance:.3e} ({distance / tolerance:.2f} x tol), "
              f"{len(meta.get('fold_regions', []))} fold region(s)")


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


def occ_rows(surface, d, tolerance):
    try:
        from OCP import GeomAbs
        from OCP.Geom import Geom_OffsetSurface
        from OCP.GeomConvert import GeomConvert_ApproxSurface
    except ImportError as err:
        print(f"  OpenCASCADE: not available ({err}); `make bench` installs "
              "bench/requirements-bench.txt (cadquery-ocp)")
        return
    offset = Geom_OffsetSurface(occ_surface(surface), float(d))
    for continuity, degree, segments in OCC_SETTINGS:
        shape = getattr(GeomAbs, f"GeomAbs_{continuity}")
        start = time.perf_counter()
        approx = GeomConvert_ApproxSurface(offset, float(tolerance), shape, shape, degree,
                                           degree, segments, 1)
        seconds = time.perf_counter() - start
        if not approx.HasResult():
            print(f"  OCC {continuity} degree <= {degree}, {segments} segments: no result "
                  f"({seconds:.2f} s)")
            continue
        result = approx.Surface()
        poles = result.NbUPoles() * result.NbVPoles()

        def evaluate(u, v):
            points = [[result.Value(float(a), float(b)) for b in v] for a in u]
            return np.array([[[p.X(), p.Y(), p.Z()] for p in row] for row in points])
        distance, radial = sampled_surface_errors(surface, d, evaluate)
        print(f"  OCC {continuity} degree <= {degree:2d}, {segments:4d} segments: {poles:6d} "
              f"poles ({result.NbUPoles()}x{result.NbVPoles()}, degree {result.UDegree()}x"
              f"{result.VDegree()}), {seconds:6.2f} s, reports done={approx.IsDone()} "
              f"max error {approx.MaxError():.3e}; REAL: distance from S + dN {distance:.3e} "
              f"({distance / tolerance:.2f} x tol), radial {radial:.3e}")


def surface_case(name, surface, d):
    diagonal = bounding_box_diagonal(surface)
    tolerance = 1e-4 * diagonal
    print(f"{name}: d = {d:.4g}, tolerance {tolerance:.3e} (1e-4 of the diagonal)")
    elber_rows(surface, d, tolerance)
    occ_rows(surface, d, tolerance)


def main():
    for d in (0.5, -0.6):
        fig1_table(d)
    sheet = bumpy_sheet()
    surface_case("bumpy bicubic sheet 12x12", sheet, 0.05 * bounding_box_diagonal(sheet))
    surface_case("bumpy bicubic sheet 12x12", sheet, 0.01 * bounding_box_diagonal(sheet))
    surface_case("torus R = 2, r = 0.5 (rational)", primitives.torus(2.0, 0.5), 0.2)


if __name__ == "__main__":
    main()
