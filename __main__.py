"""`python <repo> SUBCOMMAND ...`: load the repository folder as the package `offset_inspector`
(whatever the folder is called) and run its batch command (batch/cli.py). A library's worker
processes (batch/library.py) run this file as WORKER_RUN_NAME: they take the command's
sys.path without Blender's script folders (WORKER_SYS_PATH) and load the package under the name
the command runs it as (WORKER_PACKAGE), nothing else."""
import importlib.util
import pathlib
import sys
import types

ROOT = pathlib.Path(__file__).resolve().parent
PACKAGE = "offset_inspector"
WORKER_RUN_NAME = "__offset_inspector_worker__"


def load_package(name: str = PACKAGE) -> types.ModuleType:
    if name in sys.modules:
        return sys.modules[name]
    # Python put the repository itself first on sys.path: its folders (core, ui, ...) must not
    # shadow top-level modules of the same names
    sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != ROOT]
    parent = name.rpartition(".")[0]
    while parent and parent not in sys.modules:  # an installed extension's bl_ext.<repo>.*
        sys.modules[parent] = types.ModuleType(parent)
        parent = parent.rpartition(".")[0]
    spec = importlib.util.spec_from_file_location(
        name, ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    package = importlib.util.module_from_spec(spec)
    sys.modules[name] = package
    spec.loader.exec_module(package)
    return package


if __name__ == WORKER_RUN_NAME:
    sys.path[:] = globals().get("WORKER_SYS_PATH", sys.path)
    load_package(globals().get("WORKER_PACKAGE", PACKAGE))

if __name__ == "__main__":
    load_package()
    from offset_inspector.batch import cli

    sys.exit(cli.main(sys.argv[1:]))
