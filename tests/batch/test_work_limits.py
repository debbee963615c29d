"""Work estimated before it is done (issue 18): requests that ran out of memory after a long time
are refused at once, in one line saying what to do, within a bounded address space.

- the pair method at an angle tolerance of 1e-9 degrees (its edge sampling bisects every
  section to the cap: 2.1e7 samples on the bottle's first grid, out of 4 GB after 38 s);
- a surface of more Bezier patches than core.offset.MAX_PATCHES (a 1000 x 1000 bicubic net,
  a 2000 x 2000 bilinear one: out of memory after minutes), for offset and diagnose.
The subprocesses run under RLIMIT_AS (LIMIT bytes of address space): a refusal that came only
after the work would end in "out of memory" instead.
"""

import numpy as np
import pytest

from offset_inspector.core import offset
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import exchange
from offset_inspector.core.geometry import boundary
from offset_inspector.core.methods.satoh import work
from offset_inspector.core.methods.satoh.frame import frame_of
from offset_inspector.core.models import models
from offset_inspector.core.models.models import uniform_clamped_knots
from offset_inspector.core.splines.bspline import BSplineSurface

from ..support import assert_refused, run_limited

LIMIT = 2 ** 30  # address space of the refused runs (the interpreter and numpy take ~0.4 GB)

def run_memory_limited(*args, limit=LIMIT):
    return run_limited("RLIMIT_AS", limit, *args, timeout=300)


def net(n, degree, name="net"):
    """An n x n control net of a gently waved unit square, uniform clamped knots."""
    s = np.linspace(0.0, 1.0, n)
    x, y = np.meshgrid(s, s, indexing="ij")
    points = np.stack([x, y, 0.05 * np.sin(7 * x) * np.cos(5 * y)], -1)
    knots = uniform_clamped_knots(n, degree)
    return BSplineSurface((degree, degree), (knots, knots), points, name=name)


# ---------------------------------------------------------------- the pair's angle tolerance

def bottle_frames(distance=5.0):
    """The pair method's two frames on the bottle (as core.methods.satoh.pair makes them)."""
    body, shoulder = models.bottle()
    found = boundary.find_common_boundary(body, shoulder,
                                          1e-6 * boundary.model_size(body, shoulder))
    return [frame_of(body, distance, found.edge_a, False),
            frame_of(shoulder, distance, found.edge_b, found.reversed)]


def test_the_pair_samples_grow_as_the_angle_tolerance_shrinks_up_to_the_cap():
    frames = bottle_frames()
    counts = [work.first_grid_samples(frames, a) for a in (1.0, 0.1, 1e-9, 1e-12)]
    assert counts[0] < counts[1] < counts[2]
    assert counts[2] == counts[3]  # every section bisected to the cap: no further growth
    assert counts[0] * work.BYTES_PER_SAMPLE < work.MEMORY_BUDGET / 10


def test_an_angle_tolerance_of_1e_9_is_refused_at_once_saying_which_fits(tmp_path):
    source, output = tmp_path / "bottle.json", tmp_path / "out.json"
    exchange.write(source, models.bottle())
    result = run_memory_limited("offset", source, "--method", "pair", "--distance", "5",
                                "--tolerance", "0.1", "--angle-tolerance", "1e-9", "-o", output)
    assert_refused(result, "pair: an angle tolerance of 1e-09 degrees needs about",
                   "give an angle tolerance of at least 0.3 degrees")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bottle.json"]


def test_the_suggested_angle_tolerance_runs():
    """What the refusal suggests is itself accepted (the estimate within the budget)."""
    frames = bottle_frames()
    with pytest.raises(InputError, match="at least 0.3 degrees"):
        work.check_first_grid(frames, 0.1)
    work.check_first_grid(frames, 0.3)  # no refusal
    work.check_first_grid(frames, 1.0)


# ---------------------------------------------------------------- nets of too many patches

def test_the_patch_limit_is_counted_in_knot_spans():
    assert offset.patch_counts(net(201, 1)) == (200, 200)  # 40,000 patches: the limit
    offset.check_work([net(201, 1)])
    assert offset.patch_counts(net(202, 1)) == (201, 201)
    with pytest.raises(InputError, match=r"40,401 Bezier patches \(201 x 201 knot spans\)"):
        offset.check_work([net(202, 1)])
    # repeated knots make no span
    knots = [0, 0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1, 1]
    points = np.zeros((7, 7, 3)) + np.arange(7)[:, None, None]
    surface = BSplineSurface((3, 3), (knots, knots), points)
    assert offset.patch_counts(surface) == (2, 2)


@pytest.mark.parametrize("n, degree", [(300, 3), (260, 1)])
@pytest.mark.parametrize("command", ["offset", "diagnose"])
def test_a_net_of_too_many_patches_is_refused_before_any_work(tmp_path, n, degree, command):
    """300 x 300 bicubic (88,209 patches) and 260 x 260 bilinear (67,081): the cases of the
    1000 x 1000 bicubic and 2000 x 2000 bilinear nets, in files a test can write quickly."""
    source = tmp_path / "net.json"
    exchange.write(source, [net(n, degree)])
    out = tmp_path / ("out.json" if command == "offset" else "report")
    argv = ([command, source, "--method", "elber", "--distance", "0.01", "-o", out]
            if command == "offset" else [command, source, "--distance", "0.01", "--out", out])
    result = run_memory_limited(*argv)
    spans = n - degree
    assert_refused(result, f"net: {spans * spans:,} Bezier patches ({spans} x {spans} knot spans)",
                   "split it into surfaces of at most 40,000 patches")
    assert "progress" not in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["net.json"]
