"""The work of the pair method's first patch grid, estimated before it runs (issue 18): the
product of the edges' adaptive samples, against MEMORY_BUDGET; an angle tolerance whose first
grid does not fit is refused, naming one that does (the measurements are in the notes).
Paper: Satoh et al., Step 1 (adaptive edge samples) and Step 4 (the first grid).
Notes: docs/methods/satoh.md.
"""
from __future__ import annotations

from collections.abc import Sequence
import numpy as np

from ...errors import InputError
from .edges import adaptive_samples
from .frame import Frame
from .refinement import first_grid
from .surface import patch_edges

BYTES_PER_SAMPLE = 256            # peak memory of the pair method per sample of its first grid
MEMORY_BUDGET = 1.5 * 2**30       # bytes the first grid may need
SUGGESTED_ANGLES = (0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0)  # degrees, the refusal's advice


def first_grid_samples(frames: Sequence[Frame], angle_deg: float) -> int:
    """The exact offset points the pair method samples on its first patch grid (first_grid)
    at this angle tolerance: per surface, the distinct (patch column, t) of its t-edges' samples
    times the distinct (patch row, s) of its s-edges' ones. Later rounds refine where the error
    asks, so the peak memory is about BYTES_PER_SAMPLE times this or more. The edges are sampled
    as Step 1 samples them (1-D work: a fraction of a second)."""
    s_breaks, t_breaks = first_grid(frames)
    mt = len(t_breaks) - 1
    total = 0
    for frame, breaks in zip(frames, s_breaks):
        starts, steps = patch_edges(breaks, t_breaks)
        edge, tau, _, _ = adaptive_samples(frame, starts, steps, angle_deg)
        n_t = len(breaks) * mt  # the t-edges come first (surface.patch_edges)
        along_t = edge < n_t
        columns = np.unique(np.column_stack([edge[along_t] % mt, tau[along_t]]), axis=0)
        rows = np.unique(np.column_stack([(edge[~along_t] - n_t) // (mt + 1), tau[~along_t]]),
                         axis=0)
        total += len(rows) * len(columns)
    return total


def check_first_grid(frames: Sequence[Frame], angle_deg: float) -> None:
    """InputError, before the method's work, when its first grid at this angle tolerance needs
    more than MEMORY_BUDGET (first_grid_samples), saying which angle tolerance fits."""
    samples = first_grid_samples(frames, angle_deg)
    if samples * BYTES_PER_SAMPLE <= MEMORY_BUDGET:
        return
    fits = next((a for a in SUGGESTED_ANGLES if a > angle_deg and first_grid_samples(
        frames, a) * BYTES_PER_SAMPLE <= MEMORY_BUDGET), None)
    advice = (f"give an angle tolerance of at least {fits:g} degrees (--angle-tolerance; the "
              f"default is 1)" if fits is not None else
              "this model's knot grid is too fine for the pair method (use elber)")
    raise InputError(
        f"pair: an angle tolerance of {angle_deg:g} degrees needs about "
        f"{samples * BYTES_PER_SAMPLE / 2**30:.1f} GB ({samples:,} samples of the exact offset "
        f"on the first patch grid alone; at most {MEMORY_BUDGET / 2**30:.1f} GB are allowed): "
        f"{advice}")
