"""`make bench` is not run by `make test`, so its files are checked here: every name a bench
file imports from the package (module level or inside a function) exists, so that a move of
the engine's modules cannot leave the bench behind (ast: the bench itself is not run)."""
import ast
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BENCH_FILES = sorted((ROOT / "bench").glob("*.py"))


def package_imports(path):
    """(line, module, name) of every `from offset_inspector... import name` in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("offset_inspector"):
            for alias in node.names:
                yield node.lineno, node.module, alias.name


@pytest.mark.parametrize("path", BENCH_FILES, ids=lambda p: p.name)
def test_every_package_name_a_bench_file_imports_exists(path):
    missing = []
    for line, module, name in package_imports(path):
        target = importlib.import_module(module)
        if not hasattr(target, name):
            try:
                importlib.import_module(f"{module}.{name}")
            except ImportError:
                missing.append(f"line {line}: {module}.{name}")
    assert not missing, missing


def test_the_bench_files_are_found():
    assert len(BENCH_FILES) >= 8
