"""`make bench`: run every bench/bench_*.py (each has main() printing its figures)."""
import importlib.util
import pathlib
import sys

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
