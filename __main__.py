"""`python <repo> SUBCOMMAND ...`: load the repository folder as the package `offset_inspector`
(whatever the folder is called) and run its batch command (batch/cli.py)."""
import importlib.util
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent


def load_package():
    if "offset_inspector" in sys.modules:
        return sys.modules["offset_inspector"]
    # Python put the repository itself first on sys.path: its folders (core, ui, ...) must not
    # shadow top-level modules of the same names
    sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != ROOT]
    spec = importlib.util.spec_from_file_location(
        "offset_inspector", ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    package = importlib.util.module_from_spec(spec)
    sys.modules["offset_inspector"] = package
    spec.loader.exec_module(package)
    return package


if __name__ == "__main__":
    load_package()
    from offset_inspector.batch import cli

    sys.exit(cli.main(sys.argv[1:]))
