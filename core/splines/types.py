"""The array aliases of core's type hints (as splipy does): each is numpy's ndarray (ArrayLike:
what numpy.asarray takes), its name saying what the array holds, its shape in words below.
"""
import numpy as np
import numpy.typing as npt

Array = np.ndarray  # any array (shape in the function's docstring)
ArrayLike = npt.ArrayLike  # an array, a nested list or a number: whatever numpy.asarray takes
Points = np.ndarray  # points or vectors, the coordinates on the last axis: (..., dim)
ControlPoints = np.ndarray  # control points: (n, dim) of a curve, (nu, nv, dim) of a surface
Weights = np.ndarray  # positive weights of a rational net: its shape without the coordinate axis
Knots = np.ndarray  # a knot vector, non-decreasing: (count + degree + 1,)
Parameters = np.ndarray  # parameter values: (m,) of one parameter, (..., 2) of pairs (u, v)
Values = np.ndarray  # one scalar per point or sample: (m,) or a grid's shape
Mask = np.ndarray  # booleans, one per point, sample, span or patch
Indices = np.ndarray  # integer indices (spans, points, patches)
Matrix = np.ndarray  # a linear map as a 2-D array: (rows, columns)
Derivatives = np.ndarray  # ders[k, l]: the k-th u-, l-th v-derivative: (order+1, order+1, ..., dim)
#   (ders[k] of a curve: (order + 1, ..., dim))
Interval = tuple[float, float]  # a parameter interval (start, end)
Rectangle = tuple[Interval, Interval]  # a surface's (u, v) domain ((u0, u1), (v0, v1))
