"""Load the repository root as the package `offset_inspector`, whatever the checkout is called."""
import importlib.util
import pathlib
import sys

from hypothesis import settings

ROOT = pathlib.Path(__file__).resolve().parents[1]
# the Utah teapot ships with the tests (tests/data/README.md says where it comes from)
TEAPOT = ROOT / "tests" / "data" / "teapot.bpt"

settings.register_profile("ci", deadline=None, max_examples=60, derandomize=True)
settings.load_profile("ci")


def _load_package():
    """The same loader `python <repo> ...` uses (__main__.py), so tests import what users run."""
    spec = importlib.util.spec_from_file_location("offset_inspector_main", ROOT / "__main__.py")
    main = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(main)
    main.load_package()


_load_package()
