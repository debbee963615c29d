"""Load the repository root as the package `offset_inspector`, whatever the checkout is called."""
import importlib.util
import pathlib
import sys

from hypothesis import settings

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
TEAPOT = SHARED / "data" / "teapot.bpt"

settings.register_profile("ci", deadline=None, max_examples=60, derandomize=True)
settings.load_profile("ci")


def _load_package():
    if "offset_inspector" in sys.modules:
        return
    spec = importlib.util.spec_from_file_location(
        "offset_inspector", ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["offset_inspector"] = module
    spec.loader.exec_module(module)


_load_package()
