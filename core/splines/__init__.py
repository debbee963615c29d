"""Splines: bases, B-spline and Bezier curves and surfaces, triangular Bezier patches, knot
operations, exact spline algebra and differential geometry. The bottom layer of the engine:
imports nothing of core but core.errors."""
