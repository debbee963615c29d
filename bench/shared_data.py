"""The data the benchmarks read (bench/run.py puts this folder on the path)."""
import pathlib


def teapot_file():
    """The Utah teapot the tests ship (tests/data/teapot.bpt, tests/data/README.md)."""
    return pathlib.Path(__file__).resolve().parents[1] / "tests" / "data" / "teapot.bpt"
