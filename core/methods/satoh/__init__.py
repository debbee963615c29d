"""Satoh, Matsuyama, Konno, Tokuyama: High-quality approximation technique for two
G1-continuous offset surfaces: the pair method (Sec. 3.2-3.3) and the comparison's baselines
(Sec. 2: Farouki, Hoschek, independent)."""
