"""The engine is usable without Blender: importing every core module never imports bpy."""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]

CHECK = """
import importlib, importlib.util, pkgutil, sys
spec = importlib.util.spec_from_file_location(
    "offset_inspector", {init!r}, submodule_search_locations=[{root!r}])
pkg = importlib.util.module_from_spec(spec); sys.modules["offset_inspector"] = pkg
spec.loader.exec_module(pkg)
import offset_inspector.core as core
names = [m.name for m in pkgutil.walk_packages(core.__path__, "offset_inspector.core.")]
for name in names:
    importlib.import_module(name)
assert "bpy" not in sys.modules, "bpy was imported"
print(len(names))
"""


def test_every_core_module_imports_without_bpy():
    code = CHECK.format(init=str(ROOT / "__init__.py"), root=str(ROOT))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) >= 8
