"""Reader for the Bezier patch text format of Newell's Utah teapot (`.bpt`).

The file holds the patch count on its first line, then per patch a line "m n" (the degrees)
and (m + 1) * (n + 1) lines "x y z", row by row: each row holds the m + 1 points of one
boundary-to-boundary curve. Neighbouring teapot patches share whole rows or whole columns,
point for point, which confirms this grouping.

Each patch becomes a Bezier BSplineSurface (knots [0]*(d+1) + [1]*(d+1)) with u running along
a row and v from row to row: points[i][j] is point i of row j. With that choice S_u x S_v points
out of the teapot on every patch, so a positive offset distance thickens it outwards.
"""
from __future__ import annotations

import os
import pathlib

import numpy as np

from ..splines.bspline import BSplineSurface
from ..errors import InputError
from ..splines.types import Knots


class _Lines:
    """The non-blank lines of a text, with their 1-based line numbers, read in order."""

    def __init__(self, text, source):
        self.source = source
        self.lines = [(n, line.split()) for n, line in enumerate(text.splitlines(), 1)
                      if line.strip()]
        self.pos = 0

    def fail(self, number, problem):
        raise InputError(f"{self.source}: line {number}: {problem}")

    def next(self, what):
        if self.pos >= len(self.lines):
            raise InputError(f"{self.source}: the file ends where {what} should follow")
        self.pos += 1
        return self.lines[self.pos - 1]

    def integers(self, count, what):
        number, tokens = self.next(what)
        if len(tokens) != count or not all(t.isdigit() for t in tokens):
            self.fail(number, f"expected {what}, got {' '.join(tokens)!r}")
        return [int(t) for t in tokens]

    def points(self, count, what):
        """`count` lines of three finite numbers as a (count, 3) array."""
        rows = []
        for _ in range(count):
            number, tokens = self.next(what)
            try:
                xyz = [float(t) for t in tokens]
            except ValueError:
                xyz = []
            if len(xyz) != 3 or not np.all(np.isfinite(xyz)):
                self.fail(number, f"expected three finite numbers x y z for {what}, "
                                  f"got {' '.join(tokens)!r}")
            rows.append(xyz)
        return np.array(rows)

    def check_end(self):
        if self.pos < len(self.lines):
            self.fail(self.lines[self.pos][0], "unexpected content after the last patch")


def bezier_knots(degree: int) -> Knots:
    return np.r_[np.zeros(degree + 1), np.ones(degree + 1)]


def loads(text: str, prefix: str = "patch", source: str = "input") -> list[BSplineSurface]:
    """Bezier patches of a .bpt text as BSplineSurfaces named `prefix.NN` (NN from 00)."""
    lines = _Lines(text, source)
    (count,) = lines.integers(1, "the patch count")
    if count < 1:
        raise InputError(f"{source}: the patch count must be at least 1")
    width = max(2, len(str(count - 1)))
    patches = []
    for index in range(count):
        m, n = lines.integers(2, f"the degrees 'm n' of patch {index}")
        if min(m, n) < 1:
            raise InputError(f"{source}: patch {index}: degrees must be at least 1, got {m} {n}")
        rows = lines.points((m + 1) * (n + 1), f"patch {index}").reshape(n + 1, m + 1, 3)
        patches.append(BSplineSurface((m, n), (bezier_knots(m), bezier_knots(n)),
                                      rows.transpose(1, 0, 2), name=f"{prefix}.{index:0{width}d}"))
    lines.check_end()
    return patches


def read(path: str | os.PathLike) -> list[BSplineSurface]:
    """The patches of the .bpt file at `path`, named after its stem (teapot.bpt: teapot.00 ...)."""
    path = pathlib.Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    return loads(text, prefix=path.stem, source=str(path))
