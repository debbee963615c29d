"""Bastl, Juettler, Kosinka, Lavicka: Computing exact rational offsets of quadratic triangular
Bezier surface patches (CAD 40(2), 2008). The exact offsets, one module per step, each
importing only the ones before it (bernstein, power_form, subdivision, normals, cover, cones,
convolution, pieces, subpatches, exact_poles, exact_offset the entry); quadratic_spline, the C1
quadratic spline of a B-spline surface.
Paper: Bastl et al., Sec. 2-5 (Algorithms 1-3). Notes: docs/methods/bastl.md.
"""
