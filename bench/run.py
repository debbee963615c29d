"""`make bench`: run every bench/bench_*.py (each has main() printing its figures)."""
import importlib.util
import os
import pathlib
import sys

# One BLAS thread: the engine's matrices are small, and a second thread spinning beside it
# doubles the CPU time the figures report (Blender's sphere at its tolerance: 69 s CPU for 39 s
# wall with two) without shortening the wall time. Set before numpy is first imported.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent


def load_package():
    """Load the repository root as the package `offset_inspector` (__main__.py's loader)."""
    spec = importlib.util.spec_from_file_location("offset_inspector_main", ROOT / "__main__.py")
    main_module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(main_module)
    main_module.load_package()


def main(selected=()):
    load_package()
    for path in sorted(HERE.glob("bench_*.py")):
        if selected and path.stem not in selected and path.stem[6:] not in selected:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        print(f"== {path.stem}")
        module.main()


if __name__ == "__main__":
    main(sys.argv[1:])
