"""diagnose on many surfaces (issue 18): it grew quadratically with the surfaces (10, 20, 40
small surfaces: 6.4, 13.9, 44 s) through the join search over all pairs; join_candidates
(corners hashed) makes it linear. Figures: the join search alone for N = 10..200 separate
bicubic patches (and the search over all pairs for the smaller N), the whole diagnose for
N = 10..200 with time(2N) / time(N), and the Utah teapot's render (32 patches; over two
minutes before). CPU seconds of this process (the machine may be shared), wall in brackets."""
import contextlib
import io
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

from offset_inspector.batch import cli
from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt, exchange
from offset_inspector.core.geometry import boundary
from offset_inspector.core.inspection import diagnostics
from offset_inspector.core.models.models import uniform_clamped_knots
from offset_inspector.core.splines.bspline import BSplineSurface

from shared_data import teapot_file

ROOT = pathlib.Path(__file__).resolve().parents[1]
JOIN_COUNTS = (10, 20, 40, 80, 160, 200)
ALL_PAIRS_COUNTS = (10, 20)  # the old search: 22 ms a pair, 4 s at 20 surfaces, 7 min at 200
DIAGNOSE_COUNTS = (10, 20, 40, 80, 100, 200)


def patches(count, gap=0.5):
    """count small bicubic Bezier patches of one height field in a square grid, `gap` apart
    (0: neighbours share their edges)."""
    side = int(np.ceil(np.sqrt(count)))
    knots = uniform_clamped_knots(4)
    out = []
    for i in range(count):
        x0, y0 = (i % side) * (1 + gap), (i // side) * (1 + gap)
        s = np.linspace(0, 1, 4)
        x, y = np.meshgrid(x0 + s, y0 + s, indexing="ij")
        out.append(BSplineSurface((3, 3), (knots, knots),
                                  np.stack([x, y, 0.1 * np.sin(3 * x) * np.cos(2 * y)], -1),
                                  name=f"p{i}"))
    return out


def all_pairs(surfaces):
    found = 0
    for i, a in enumerate(surfaces):
        for b in surfaces[i + 1:]:
            with contextlib.suppress(InputError):
                found += boundary.common_boundary_or_none(a, b) is not None
    return found


def timed(call):
    start, cpu = time.perf_counter(), time.process_time()
    value = call()
    return time.process_time() - cpu, time.perf_counter() - start, value


def ratios(counts, seconds):
    by = dict(zip(counts, seconds))
    return ", ".join(f"t({2 * n})/t({n}) = {by[2 * n] / by[n]:.2f}" for n in counts
                     if 2 * n in by and by[n] > 0)


def join_search():
    print("join search (diagnostics._joins), N separate patches / the same touching:")
    cpu_times = []
    for count in JOIN_COUNTS:
        apart, touching = patches(count), patches(count, gap=0.0)
        cpu, wall, found = timed(lambda: list(diagnostics._joins(apart, {})))
        cpu_t, wall_t, joined = timed(lambda: list(diagnostics._joins(touching, {})))
        cpu_times.append(cpu)
        line = (f"  N = {count}: {cpu:.3f} s CPU ({wall:.3f} s), {len(found)} joins; touching:"
                f" {cpu_t:.3f} s ({wall_t:.3f} s), {sum(i != j for i, j, _ in joined)} joins")
        if count in ALL_PAIRS_COUNTS:
            old_cpu, old_wall, _ = timed(lambda: all_pairs(apart))
            line += f"; all pairs (before): {old_cpu:.2f} s CPU ({old_wall:.2f} s)"
        print(line)
    print(f"  {ratios(JOIN_COUNTS, cpu_times)}")


def diagnose_many():
    print("diagnose FILE --distance 0.05 (default methods), N separate bicubic patches:")
    cpu_times = []
    with tempfile.TemporaryDirectory() as folder:
        for count in DIAGNOSE_COUNTS:
            source = pathlib.Path(folder) / f"grid{count}.json"
            exchange.write(source, patches(count))
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                cpu, wall, code = timed(lambda: cli.main(
                    ["diagnose", str(source), "--distance", "0.05", "--out",
                     str(pathlib.Path(folder) / f"out{count}")]))
            progress = sum(line.startswith("offset_inspector: progress") for line in
                           err.getvalue().splitlines())
            cpu_times.append(cpu)
            print(f"  N = {count}: {cpu:.1f} s CPU ({wall:.1f} s), {cpu / count:.3f} s a surface,"
                  f" exit {code}, {progress} progress lines")
    print(f"  {ratios(DIAGNOSE_COUNTS, cpu_times)} (before: t(20)/t(10) = 2.2, t(40)/t(20) = 3.2)")


def teapot_render():
    path = teapot_file()
    with tempfile.TemporaryDirectory() as folder:
        source = pathlib.Path(folder) / "teapot.json"
        exchange.write(source, bpt.read(path))
        start = time.perf_counter()
        result = subprocess.run([sys.executable, str(ROOT), "render", str(source), "--distance",
                                 "0.1", "--diagnostic", "cusp", "--out",
                                 str(pathlib.Path(folder) / "pictures")],
                                capture_output=True, text=True)
        wall = time.perf_counter() - start
    if result.returncode != 0:
        print(f"teapot render: exit {result.returncode}: {result.stderr.strip()[-200:]}")
        return
    progress = sum(line.startswith("offset_inspector: progress") for line in
                   result.stderr.splitlines())
    print(f"render teapot (32 patches, cusp, default methods, one view): {wall:.1f} s wall "
          f"(a process of its own, bpy included; before: over 2 min), {progress} progress lines")


def main():
    join_search()
    diagnose_many()
    teapot_render()


if __name__ == "__main__":
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import run as runner
    runner.load_package()
    main()
