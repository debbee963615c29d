"""Bastl, Juettler, Kosinka, Lavicka: Computing exact rational offsets of quadratic triangular
Bezier surface patches (CAD 40(2), 2008): the exact offsets (exact_offset, Sec. 2-4, Algorithms
1-3; exact_poles, the one-parameter normals and pole corners) and the C1 quadratic spline of a
B-spline surface (quadratic_spline, Sec. 5)."""
