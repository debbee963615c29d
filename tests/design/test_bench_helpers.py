"""The exact method's bench reads the pieces' meta with the engine's own types (a change of
the meta's form broke `make bench` unseen: make test checks the bench's imports, not its
runs). Its figure helpers run here on Example 1 (no timing, a few tens of milliseconds)."""
import importlib.util
import pathlib

from offset_inspector.core.methods.bastl import exact_offset as eo

BENCH = pathlib.Path(__file__).resolve().parents[2] / "bench" / "bench_exact.py"


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_exact", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_exact_bench_s_figures_come_out_of_example_1():
    """Example 1's one piece: the Gauss image fills 0.897 of our cover and 0.339 of the loose
    one around its bounding box (the README's figures), its offset error is rounding."""
    bench = load_bench()
    patch = bench.example1()
    pieces = eo.offset_patch(patch, 0.25)
    ours, loose = bench.box_cover_ratio(pieces[0])
    assert abs(ours - 0.897) < 5e-3 and abs(loose - 0.339) < 5e-3
    assert bench.max_error(patch, pieces, 0.25, steps=20) < 1e-12
