"""Load the repository root as the package `offset_inspector`, whatever the checkout is called."""
import atexit
import importlib.util
import os
import pathlib
import sys

import pytest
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


# The bpy modules before 5.0 may not survive their own interpreter exit once the extension was
# enabled (4.2.23: a segfault, rc 139, after a run whose tests all passed; 4.5.18: a hang with
# classes still registered). A process that imported bpy therefore leaves with pytest's own
# status as soon as the interpreter starts to exit: the first exit handler to run (the last
# registered, after pytest has reported, unconfigured and stopped capturing) ends it there.
@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session):
    if "bpy" in sys.modules:
        atexit.register(_exit_now, session)


def _exit_now(session):
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    os._exit(int(session.exitstatus))
