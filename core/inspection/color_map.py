"""Perceptual colour maps: scalar values in [lo, hi] -> scene-linear RGBA, vectorised.

Two compact tables of sRGB stops, interpolated piecewise linearly and then decoded to linear
light (Blender's FLOAT_COLOR attributes hold scene-linear values):
- SEQUENTIAL: viridis (van der Walt and Smith, matplotlib 1.5), 9 equally spaced stops;
  lightness rises monotonically from dark violet to yellow.
- DIVERGING: Moreland's "cool to warm" (Moreland 2009, "Diverging Color Maps for Scientific
  Visualization"), 9 stops; blue -> light grey at the centre -> red.
Values outside [lo, hi] are clamped; NaN values get NAN_COLOR.
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..splines.types import Array, ArrayLike, Values

SEQUENTIAL = np.array([
    (68, 1, 84), (71, 44, 122), (59, 81, 139), (44, 113, 142), (33, 144, 141),
    (39, 173, 129), (92, 200, 99), (170, 220, 50), (253, 231, 37)]) / 255.0

DIVERGING = np.array([
    (59, 76, 192), (98, 130, 234), (141, 176, 254), (184, 208, 249), (221, 221, 221),
    (245, 196, 173), (244, 154, 123), (222, 96, 77), (180, 4, 38)]) / 255.0

TABLES = {"sequential": SEQUENTIAL, "diverging": DIVERGING}
NAN_COLOR = (0.5, 0.5, 0.5, 1.0)  # linear mid grey


def srgb_to_linear(c: ArrayLike) -> Array:
    """IEC 61966-2-1 sRGB decoding: c / 12.92 below 0.04045, ((c + 0.055) / 1.055)^2.4 above."""
    c = np.asarray(c, dtype=float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def normalise(values: ArrayLike, lo: float, hi: float) -> Values:
    """(values - lo) / (hi - lo) clamped to [0, 1]; a constant range (lo == hi) maps to 0.5."""
    lo, hi = float(lo), float(hi)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError(f"colour map: range [{lo}, {hi}] must be finite")
    if hi < lo:
        raise InputError(f"colour map: range [{lo}, {hi}] has hi < lo")
    values = np.asarray(values, dtype=float)
    if hi == lo:
        return np.where(np.isnan(values), np.nan, 0.5)
    return np.clip((values - lo) / (hi - lo), 0.0, 1.0)


def apply(values: ArrayLike, lo: float, hi: float, table: str | ArrayLike = "sequential") -> Array:
    """Linear RGBA (..., 4) for every value; `table` is a name of TABLES or an (n, 3) sRGB array."""
    stops = TABLES[table] if isinstance(table, str) else np.asarray(table, dtype=float)
    t = normalise(values, lo, hi)
    nan = np.isnan(t)
    x = np.where(nan, 0.0, t) * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[..., None]
    srgb = stops[i] * (1.0 - f) + stops[i + 1] * f
    rgba = np.concatenate([srgb_to_linear(srgb), np.ones(t.shape + (1,))], axis=-1)
    rgba[nan] = NAN_COLOR
    return rgba


def sequential(values: ArrayLike, lo: float, hi: float) -> Array:
    return apply(values, lo, hi, "sequential")


def diverging(values: ArrayLike, lo: float, hi: float, centre: float | None = None) -> Array:
    """Diverging map; with `centre`, the grey middle sits at `centre` (each side scaled alone)."""
    if centre is None:
        return apply(values, lo, hi, "diverging")
    lo, hi, centre = float(lo), float(hi), float(centre)
    if not lo <= centre <= hi:
        raise InputError(f"colour map: centre {centre} is outside [{lo}, {hi}]")
    values = np.asarray(values, dtype=float)
    below = 0.5 * normalise(values, lo, centre) if lo < centre else np.full(values.shape, 0.5)
    above = 0.5 + 0.5 * normalise(values, centre, hi) if centre < hi else np.full(values.shape, 0.5)
    t = np.where(values <= centre, below, above)
    return apply(t, 0.0, 1.0, "diverging")
