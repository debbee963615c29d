"""The pair method in the paper's setting (Satoh et al., Sec. 4): offset distance 5, boundary and
interior tolerance 0.1, angle tolerance 1 degree, on models about 80 across. The paper took
4.0 s (bottle, Fig. 7) and 1.8 s (lever, Fig. 8) on a 2.2 GHz Core 2 Duo; we aim under 0.5 s.
Models: the demo bottle (80 tall) and two neighbouring teapot patches (rim and body, joined G1
with a cross-boundary ratio of about 4) scaled to 80 across. Best of several runs."""
import pathlib
import time

import numpy as np

from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import boundary
from offset_inspector.core.methods.satoh import pair
from offset_inspector.core.models import models
from offset_inspector.core.splines.bspline import BSplineSurface

from shared_data import teapot_file

DISTANCE, TOLERANCE, ANGLE = 5.0, 0.1, 1.0
PAPER_SECONDS = {"bottle": 4.0, "teapot rim + body": 1.8}
TARGET_SECONDS = 0.5
REPEAT = 3


def teapot_pair(size=80.0):
    """Teapot patches 0 (rim) and 4 (body), scaled so the pair is `size` across."""
    path = teapot_file()
    if path is None:
        return None
    patches = bpt.read(path)
    a, b = patches[0], patches[4]
    scale = size / boundary.model_size(a, b)
    return [BSplineSurface(s.degree, s.knots, s.points * scale, name=s.name) for s in (a, b)]


def run(sources):
    """Best wall-clock and best CPU seconds of REPEAT runs (CPU time is what a busy machine
    does not inflate), and the results."""
    wall, cpu, results = np.inf, np.inf, None
    for _ in range(REPEAT):
        start, start_cpu = time.perf_counter(), time.process_time()
        results = pair.offset_entities(sources, DISTANCE, TOLERANCE, ANGLE)
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return wall, cpu, results


def main():
    cases = {"bottle": models.bottle(), "teapot rim + body": teapot_pair()}
    print(f"pair method: distance {DISTANCE}, tolerance {TOLERANCE}, angle {ANGLE} degree")
    for name, sources in cases.items():
        if sources is None:
            print(f"{name}: skipped (teapot.bpt not found)")
            continue
        wall, seconds, results = run(sources)
        size = boundary.model_size(*sources)
        meta = results[0].meta
        grids = " + ".join(f"{r.meta['grid'][0]}x{r.meta['grid'][1]}" for r in results)
        errors = ", ".join(f"{r.meta['max_error']:.4f}" for r in results)
        print(f"{name} (bounding-box diagonal {size:.1f}): {seconds:.3f} s CPU, {wall:.3f} s "
              f"wall (paper {PAPER_SECONDS[name]} s, "
              f"ratio {PAPER_SECONDS[name] / seconds:.1f}x; target {TARGET_SECONDS} s: "
              f"{'met' if seconds <= TARGET_SECONDS else 'missed'}); patches {grids} = "
              f"{sum(r.meta['patches'] for r in results)}, {meta['couples']} couples, "
              f"rounds {meta['rounds']}; max error {errors} (tolerance {TOLERANCE}); "
              f"gap {meta['max_gap']:.2e} ({meta['max_gap'] / size:.1e} of size), crease "
              f"{meta['max_crease_deg']:.2e} deg; flags {meta['flags'] or 'none'}")


if __name__ == "__main__":
    import sys
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import run as runner
    runner.load_package()
    main()
