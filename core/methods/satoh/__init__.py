"""Satoh, Matsuyama, Konno, Tokuyama: High-quality approximation technique for two
G1-continuous offset surfaces. The pair method, one module per step of the paper: pair (the
entry: input checks, results), frame (the canonical (s, t) frame of a surface), edges (Step 1,
patch edges), surface (Steps 1 and 3 on one surface's patch grid), becker (Step 3, Becker's C1
adjustments), constraints (Sec. 3.3, G1 and C1 along the common boundary), least_moves
(Appendix A), profile_errors (Step 2, errors and bisection), refinement (the loop and the dense
check); and baselines (Sec. 2: Farouki, Hoschek, independent)."""
