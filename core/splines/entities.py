"""The engine's geometric entities as one type, for the signatures of the readers, the methods and
the inspection: B-spline curves and surfaces and triangular Bezier patches."""
from .bspline import BSplineCurve, BSplineSurface
from .triangular import TriangularBezier

Entity = BSplineCurve | BSplineSurface | TriangularBezier
