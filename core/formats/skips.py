"""What a CAD reader cannot take is skipped and counted, never dropped silently: `Skip` carries
one entity's reason, `Skipped` counts them per kind and reason and gives the reader's report
lines ("skipped N x KIND: REASON", sorted)."""
from __future__ import annotations

import collections
from collections.abc import Callable

from ..errors import InputError
from ..splines.bspline import BSplineCurve, BSplineSurface


class Skip(Exception):
    """An entity the engine cannot take (yet): the reason goes into the report."""


class Skipped:
    """Skipped entities counted per (kind, reason)."""

    def __init__(self) -> None:
        self.counts = collections.Counter()

    def add(self, kind: object, why: object) -> None:
        self.counts[(str(kind), str(why))] += 1

    def report(self) -> list[str]:
        return [f"skipped {n} x {kind}: {why}" for (kind, why), n in sorted(self.counts.items())]


def trimmed(surface: BSplineSurface, loops: list[list[BSplineCurve]],
            prepare: Callable[[BSplineSurface, list], tuple[list, float]]) -> BSplineSurface:
    """The surface with its trimming loops prepared (`prepare(surface, loops)` -> (loops, gap):
    formats.trims.prepare) as `trims` and the largest gap in meta `trim_gap`; loops it refuses
    skip the face with its reason."""
    if loops:
        try:
            loops, surface.meta["trim_gap"] = prepare(surface, loops)
        except InputError as err:
            raise Skip(str(err).split(": ", 1)[1]) from None
        surface.trims = loops
    return surface
