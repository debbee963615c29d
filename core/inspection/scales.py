"""Colour scales with a meaning: one `Scale` per shown attribute, made by `scale_of` from the
values and the tolerance / angle tolerance, read by the colour mapping (`Scale.colours`) and by
every legend (bridge.legend draws `Scale.legend_texts`).

- offset error and gap: linear on [0, tolerance]; values beyond the tolerance in OVER_COLOR;
- crease: log10 on [floor, angle tolerance], everything at or below the floor (numerical noise,
  "<= floor") in the bottom colour, beyond the angle tolerance in OVER_COLOR;
- cusp d * kappa: diverging about 1 (where the offset folds), symmetric, clamped to
  [1 - CUSP_HALF_RANGE[1], 1 + CUSP_HALF_RANGE[1]];
- curvatures: diverging about 0 on the robust range +-percentile(|v|, CURVATURE_PERCENTILE),
  the outliers beyond clamped and counted;
- draft: diverging about 0 on +-max |v|; zebra: black and white stripes on [0, 1];
- loops (oi_loop, core.inspection.loops): over the cusp map of an offset, its loop vertices
  in LOOP_COLOR with a LOOP entry in the legend (CUSP/LOOP).
"""
from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from . import color_map
from .diagnostics import counted
from ..errors import InputError
from ..splines.bspline import default_tolerance
from ..splines.entities import Entity
from ..splines.types import Array, ArrayLike, Mask, Values

# linear RGBA of values beyond a tolerance: a saturated red, a hue the sequential map (viridis:
# violet - blue - green - yellow) never takes
OVER_COLOR = tuple(float(c) for c in color_map.srgb_to_linear((0.89, 0.10, 0.11))) + (1.0,)
# linear RGBA of the vertices on a loop of an offset (core.inspection.loops: closer than |d| to
# the base, not on the true offset), painted over the cusp map: a green the diverging map
# (blue - grey - red) never takes
LOOP_COLOR = tuple(float(c) for c in color_map.srgb_to_linear((0.10, 0.75, 0.20))) + (1.0,)
LOOP = "oi_loop"   # the mask attribute the LOOP entry shows
LOOP_SHOWN_ON = ("oi_cusp",)  # the scales whose pictures show the loops (CUSP/LOOP)
STRIPES = np.array([(0.02, 0.02, 0.02), (0.98, 0.98, 0.98)])  # sRGB stops of the zebra map
# Crease floor: CREASE_DECADES below the angle tolerance, and never below CREASE_NOISE_DEG.
# Four decades are what a nine-stop bar tells apart; 1e-6 degrees (1.7e-8 rad, about the square
# root of the double epsilon) is the angle two unit normals computed through Newton foot points
# (converged to sqrt(eps)) can disagree by on a G1 join: the 5.9e-7 degree "crease" of a pair
# offset is noise and must look like zero.
CREASE_DECADES = 4
CREASE_NOISE_DEG = 1e-6
CUSP_CENTRE = 1.0
CUSP_HALF_RANGE = (1.0, 2.0)   # the cusp scale's half width: at least [0, 2], at most [-1, 3]
CURVATURE_PERCENTILE = 98.0    # curvature scales reach the 98th percentile of |value|
CLAMP_SLACK = 1e-6            # values beyond a diverging range by less (of its half width) are
                               # not counted as clamped: rounding (Blender keeps float32)
KINDS = ("linear", "log", "diverging", "stripes")

# attribute -> (kind, what the legend calls it)
MEASURES = {
    "oi_offset_error": ("linear", "offset error: distance from S + d N"),
    "oi_gap": ("linear", "gap along the joins (distance)"),
    "oi_crease_deg": ("log", "crease along the joins (normal angle, degrees)"),
    "oi_cusp": ("diverging", "cusp d * kappa (the offset folds at >= 1)"),
    "oi_gauss": ("diverging", "Gaussian curvature K"),
    "oi_mean": ("diverging", "mean curvature H"),
    "oi_kmin": ("diverging", "principal curvature kmin"),
    "oi_kmax": ("diverging", "principal curvature kmax"),
    "oi_draft_deg": ("diverging", "draft angle (degrees, negative = undercut)"),
    "oi_zebra": ("stripes", "zebra: reflection lines"),
}
CURVATURES = ("oi_gauss", "oi_mean", "oi_kmin", "oi_kmax")


@dataclass(frozen=True)
class Scale:
    """How one attribute's values become colours, and what its legend says: kind (KINDS), the
    range [lo, hi], floor (log: values at or below show the bottom colour), centre (diverging:
    the grey middle), over_color (linear RGBA of values above hi; None: clamped to the top
    colour), label (the measure), and how many of the values it was made from lie below lo /
    above hi (clamped or shown in over_color; a log scale's values under its floor are not
    counted: they are "<= floor")."""
    attribute: str
    kind: str
    lo: float
    hi: float
    label: str
    floor: float | None = None
    centre: float | None = None
    over_color: tuple | None = None
    below: int = 0
    above: int = 0
    looped: int | None = None   # vertices on a loop shown in LOOP_COLOR (None: no LOOP entry)

    def position(self, values: ArrayLike) -> Array:
        """Where values sit on the bar, in [0, 1] (NaN stays NaN)."""
        values = np.asarray(values, dtype=float)
        if self.kind == "log":  # the bar is log10 from the floor to hi
            logs = np.log10(np.maximum(values, self.floor))
            return color_map.normalise(np.where(np.isnan(values), np.nan, logs),
                                       np.log10(self.floor), np.log10(self.hi))
        if self.kind == "diverging":  # each side of the centre scaled on its own
            below = 0.5 * color_map.normalise(values, self.lo, self.centre) \
                if self.lo < self.centre else np.full(values.shape, 0.5)
            above = 0.5 + 0.5 * color_map.normalise(values, self.centre, self.hi) \
                if self.centre < self.hi else np.full(values.shape, 0.5)
            return np.where(np.isnan(values), np.nan,
                            np.where(values <= self.centre, below, above))
        return color_map.normalise(values, self.lo, self.hi)

    def colours(self, values: ArrayLike, loop: ArrayLike | None = None) -> Array:
        """Linear RGBA (..., 4) of the values on this scale; with `loop` (a mask like the
        values, oi_loop) on a scale with a LOOP entry, the loop vertices in LOOP_COLOR."""
        values = np.asarray(values, dtype=float)
        table = {"diverging": "diverging", "stripes": STRIPES}.get(self.kind, "sequential")
        rgba = color_map.apply(self.position(values), 0.0, 1.0, table)
        if self.over_color is not None:
            rgba[values > self.hi] = self.over_color
        if loop is not None and self.looped is not None:
            rgba[np.asarray(loop, bool)] = LOOP_COLOR
        return rgba

    def bar(self, count: int) -> Values:
        """`count` values evenly spaced along the bar, lo (or the floor) to hi."""
        if self.kind == "log":
            return np.geomspace(self.floor, self.hi, count)
        return np.linspace(self.lo, self.hi, count)

    def legend_texts(self) -> dict[str, str | None]:
        """{title, low, high, over, clamped, loop}: the legend's words (over, clamped and loop
        None where there is nothing to say)."""
        low = f"<= {self.floor:.3g}" if self.kind == "log" else f"{self.lo:.3g}"
        title = self.label + (f", log scale from {self.floor:.3g}" if self.kind == "log" else "")
        anchor = "angle tolerance" if self.attribute == "oi_crease_deg" else "tolerance"
        over = (f"> {self.hi:.3g}: beyond the {anchor} ({self.above})"
                if self.over_color is not None else None)
        clamped = None
        if self.over_color is None and (self.below or self.above):
            clamped = f"clamped: {self.below} below {self.lo:.3g}, {self.above} above {self.hi:.3g}"
        loop = None if self.looped is None else (
            f"loop: nearer than |d| to the base, not the true offset ({self.looped})")
        return {"title": title, "low": low, "high": f"{self.hi:.3g}", "over": over,
                "clamped": clamped, "loop": loop}

    def summary(self) -> str:
        """The legend in one line (index.html's captions)."""
        texts = self.legend_texts()
        return "; ".join(t for t in (texts["title"], f"{texts['low']} to {texts['high']}",
                                     texts["over"], texts["clamped"], texts["loop"]) if t)

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_json(cls, text: str) -> Scale:
        fields = json.loads(text)
        if fields.get("over_color") is not None:
            fields["over_color"] = tuple(fields["over_color"])
        return cls(**fields)


def _positive(value, name, attribute):
    if value is None or not np.isfinite(value) or value <= 0:
        raise InputError(f"{attribute}: its colour scale needs a positive finite {name}, "
                         f"got {value!r}")
    return float(value)


def crease_floor(angle_tolerance_deg: float) -> float:
    """The crease scale's floor: CREASE_DECADES below the angle tolerance, at least
    CREASE_NOISE_DEG (while that stays under the tolerance)."""
    floor = angle_tolerance_deg * 10.0 ** -CREASE_DECADES
    return max(floor, CREASE_NOISE_DEG) if CREASE_NOISE_DEG < angle_tolerance_deg else floor


def scale_of(attribute: str, values: ArrayLike, tolerance: float | None = None,
             angle_tolerance_deg: float | None = None, loop: ArrayLike | None = None) -> Scale:
    """The Scale of an attribute for these values (the ones that count: inside the trims, every
    picture sharing the scale), anchored to `tolerance` (offset error, gap) or
    `angle_tolerance_deg` (crease); InputError when the anchor it needs is not positive. With
    `loop` (oi_loop of the same vertices) a scale of LOOP_SHOWN_ON gets its LOOP entry (the
    count of loop vertices)."""
    scale = _scale_of(attribute, values, tolerance, angle_tolerance_deg)
    if loop is not None and attribute in LOOP_SHOWN_ON:
        scale = replace(scale, looped=int(np.count_nonzero(np.asarray(loop, bool))))
    return scale


def _scale_of(attribute, values, tolerance, angle_tolerance_deg):
    if attribute not in MEASURES:
        raise InputError(f"no colour scale for '{attribute}' (known: {', '.join(MEASURES)})")
    kind, label = MEASURES[attribute]
    values = np.asarray(values, dtype=float).ravel()
    values = values[~np.isnan(values)]
    if attribute in ("oi_offset_error", "oi_gap"):
        hi = _positive(tolerance, "tolerance", attribute)
        return Scale(attribute, kind, 0.0, hi, label, over_color=OVER_COLOR,
                     above=int(np.sum(values > hi)))
    if attribute == "oi_crease_deg":
        hi = _positive(angle_tolerance_deg, "angle tolerance", attribute)
        return Scale(attribute, kind, 0.0, hi, label, floor=crease_floor(hi),
                     over_color=OVER_COLOR, above=int(np.sum(values > hi)))
    if kind == "stripes":
        return Scale(attribute, kind, 0.0, 1.0, label)
    if attribute == "oi_cusp":
        centre = CUSP_CENTRE
        reach = float(np.max(np.abs(values - centre), initial=0.0))
        half = float(np.clip(reach, *CUSP_HALF_RANGE))
    elif attribute in CURVATURES:  # robust: the outliers (a near-degenerate tip) are clamped
        centre = 0.0
        half = float(np.percentile(np.abs(values), CURVATURE_PERCENTILE)) if values.size else 0.0
    else:
        centre = 0.0
        half = float(np.max(np.abs(values), initial=0.0))
    lo, hi = centre - half, centre + half
    slack = CLAMP_SLACK * max(half, np.finfo(float).tiny)  # a constant K in float32: none
    return Scale(attribute, kind, lo, hi, label, centre=centre,
                 below=int(np.sum(values < lo - slack)), above=int(np.sum(values > hi + slack)))


def worst_index(attribute: str, values: ArrayLike, where: Mask | slice = slice(None)) -> int | None:
    """The index of the value a picture of `attribute` must show (the one its legend's far end
    stands for), among values[where]: the largest offset error, gap, crease and cusp d * kappa
    (where the offset folds most), the lowest draft (the deepest undercut), the curvature
    farthest from 0; None for zebra (no value is worse than another) or when none counts."""
    if attribute not in MEASURES:
        raise InputError(f"no colour scale for '{attribute}' (known: {', '.join(MEASURES)})")
    values = np.asarray(values, dtype=float)
    candidates = np.arange(len(values))[where]
    chosen = values[candidates]
    keep = ~np.isnan(chosen)
    candidates, chosen = candidates[keep], chosen[keep]
    if MEASURES[attribute][0] == "stripes" or not len(chosen):
        return None
    badness = (-chosen if attribute == "oi_draft_deg"
               else np.abs(chosen) if attribute in CURVATURES else chosen)
    return int(candidates[np.argmax(badness)])


def colour(attribute: str, values: ArrayLike, where: Mask | slice | None = None,
           tolerance: float | None = None,
           angle_tolerance_deg: float | None = None) -> tuple[Array, Scale]:
    """(linear RGBA (m, 4) of every value, its Scale): the scale made from values[where] (the
    vertices that count, diagnostics.counted) when given, else from all of them."""
    values = np.asarray(values, dtype=float)
    scale = scale_of(attribute, values if where is None else values[where], tolerance,
                     angle_tolerance_deg)
    return scale.colours(values), scale


def shared_scale(attribute: str, parts: Iterable[tuple[Sequence[Entity], dict]],
                 default_angle_deg: float) -> Scale:
    """The one Scale of `attribute` over several painted parts [(entities, {attribute:
    values})]: made from every part's vertices that count (diagnostics.counted), anchored to
    tolerances_of all their entities; with a LOOP entry (scale_of) when some part holds
    oi_loop. Objects painted together, and the pictures of one diagnostic in one index.html,
    share it."""
    parts = list(parts)
    tolerance, angle = tolerances_of([e for entities, _ in parts for e in entities],
                                     default_angle_deg)
    values = [np.asarray(v[attribute], dtype=float)[counted(v)] for _, v in parts]
    looped = [np.asarray(v[LOOP], bool)[counted(v)] for _, v in parts if LOOP in v]
    return scale_of(attribute, np.concatenate(values) if values else np.zeros(0), tolerance,
                    angle, np.concatenate(looped) if looped else None)


def tolerances_of(entities: Sequence[Entity],
                  default_angle_deg: float) -> tuple[float, float]:
    """(tolerance, angle tolerance in degrees) the scales of these entities are anchored to: the
    largest meta 'tolerance' / 'angle_tolerance' among them (the offsets' own), else
    default_tolerance(*entities) (what every method takes when given none) and
    default_angle_deg."""
    tolerances = [e.meta["tolerance"] for e in entities if e.meta.get("tolerance")]
    angles = [e.meta["angle_tolerance"] for e in entities if e.meta.get("angle_tolerance")]
    return (float(max(tolerances)) if tolerances else default_tolerance(*entities),
            float(max(angles)) if angles else float(default_angle_deg))
