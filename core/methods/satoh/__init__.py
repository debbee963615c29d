"""Satoh, Matsuyama, Konno, Tokuyama: High-quality approximation technique for two
G1-continuous offset surfaces. The pair method, one module per step of the paper (pair the
entry, frame, edges, surface, becker, constraints, least_moves, profile_errors, refinement,
work) and baselines (Sec. 2: Farouki, Hoschek, independent).
Paper: Satoh et al., Sec. 2-3 and Appendix A. Notes: docs/methods/satoh.md.
"""
