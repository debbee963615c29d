"""Blender integration tests: the real bpy module, the extension installed from its zip.

Blender's user folders point at a throw-away folder. That must happen before the first
`import bpy` of the process, so it happens here, when pytest imports this conftest.

The zip is built once per session by tools/build.py (the code `make build` runs: fetch the
bundled wheel if missing, validate, build; about 0.3 s once the wheel is there), so a test
never installs a stale zip; installing it takes about 0.25 s.
"""
import atexit
import importlib.util
import os
import pathlib
import shutil
import sys
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
USER_RESOURCES = pathlib.Path(tempfile.mkdtemp(prefix="offset-inspector-blender-user-"))
atexit.register(shutil.rmtree, USER_RESOURCES, ignore_errors=True)
BPY_IMPORTED_TOO_EARLY = "bpy" in sys.modules
os.environ["BLENDER_USER_RESOURCES"] = str(USER_RESOURCES)


def _load_build_tool():
    spec = importlib.util.spec_from_file_location("offset_inspector_build",
                                                  ROOT / "tools" / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build_tool = _load_build_tool()
EXTENSION_ID = build_tool.read_manifest()["id"]
EXTENSION_MODULE = f"bl_ext.user_default.{EXTENSION_ID}"


def pytest_sessionfinish():
    """Remove the user folder now: tests/conftest.py ends a process that imported bpy before
    the interpreter's exit handlers run."""
    shutil.rmtree(USER_RESOURCES, ignore_errors=True)


@pytest.fixture(scope="session")
def build():
    """tools/build.py as a module (build_extension, validate, pinned_versions, ...)."""
    return build_tool


@pytest.fixture(scope="session")
def user_resources():
    """The throw-away folder Blender uses as its user folder in this session."""
    return USER_RESOURCES


@pytest.fixture(scope="session")
def extension_zip(tmp_path_factory):
    """The extension zip, built by tools/build.py for this session."""
    return build_tool.build_extension(tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="session")
def addon(extension_zip):
    """The extension installed from its zip into the throw-away user folder, and enabled.

    Returns its module, `bl_ext.user_default.offset_inspector`.
    """
    import bpy
    user = bpy.utils.resource_path("USER")
    if BPY_IMPORTED_TOO_EARLY or not user.startswith(str(USER_RESOURCES)):
        pytest.fail("bpy was imported before tests/blender/conftest.py set BLENDER_USER_RESOURCES: "
                    "import bpy only inside Blender tests (fixtures or test functions)")
    bpy.ops.extensions.package_install_files(
        filepath=str(extension_zip), repo="user_default", enable_on_install=True)
    if EXTENSION_MODULE not in bpy.context.preferences.addons:
        pytest.fail(f"{EXTENSION_MODULE} installed but is not enabled")
    return sys.modules[EXTENSION_MODULE]


@pytest.fixture
def scene(addon):
    """The current scene, emptied: no objects, no orphan data, default panel settings.

    (Not read_factory_settings: that would disable the extension.)
    """
    import bpy
    from offset_inspector.bridge.render import clear_scene
    current = bpy.context.scene
    for collection in list(bpy.data.collections):
        bpy.data.collections.remove(collection)
    clear_scene()  # the objects, then the orphan data
    current.property_unset("offset_inspector")
    return current


@pytest.fixture
def bpy(scene):
    """The bpy module, on an empty scene with the extension enabled."""
    import bpy
    return bpy
