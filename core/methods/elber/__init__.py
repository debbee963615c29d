"""Elber, Cohen: Error bounded variable distance offset operator (UUCS-91-001, 1991): the offset
with its certificate (elber, Sec. 2-3, Alg. 2.1) and the loop trimming of curves (curve_loops,
Sec. 4).
Paper: Elber & Cohen, Sec. 2-4 (Alg. 2.1). Notes: docs/methods/elber.md.
"""
