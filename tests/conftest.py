"""Load the repository root as the package `offset_inspector`, whatever the checkout is called."""
import importlib.util
import os
import pathlib
import sys

from hypothesis import settings

ROOT = pathlib.Path(__file__).resolve().parents[1]
# the project's shared folder (papers, test data) sits beside the checkout; a clone elsewhere
# finds it through OFFSET_INSPECTOR_SHARED or at the workplace's own place
SHARED = next((p for p in (pathlib.Path(os.environ.get("OFFSET_INSPECTOR_SHARED", ROOT.parent / "shared")),
                           ROOT.parent / "shared", pathlib.Path("/work/shared"))
               if (p / "data" / "teapot.bpt").exists()), ROOT.parent / "shared")
TEAPOT = SHARED / "data" / "teapot.bpt"

settings.register_profile("ci", deadline=None, max_examples=60, derandomize=True)
settings.load_profile("ci")


def _load_package():
    """The same loader `python <repo> ...` uses (__main__.py), so tests import what users run."""
    spec = importlib.util.spec_from_file_location("offset_inspector_main", ROOT / "__main__.py")
    main = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(main)
    main.load_package()


_load_package()
