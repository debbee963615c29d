"""Bastl, Juettler, Kosinka, Lavicka: Computing exact rational offsets of quadratic triangular
Bezier surface patches (CAD 40(2), 2008). The exact offsets (Sec. 2-4), one module per step,
each importing only the ones before it: bernstein (exact Bernstein algebra), power_form (Eq. 4,
the D matrices (20-23), the parabolic lines (8)), subdivision (Algorithm 1), normals, cover
(Algorithm 2), cones (38)-(39), convolution (Algorithm 3), pieces (the offset pieces),
subpatches (Algorithms 2-3 on Algorithm 1's sub-patches), exact_poles (the one-parameter
normals and pole corners), exact_offset (one patch's dispatch, the method's entry). The C1
quadratic spline of a B-spline surface: quadratic_spline (Sec. 5)."""
