"""`make bench` is not run by `make test`, so its files are checked here: every name a bench
file imports from the package (module level or inside a function) exists, so that a move of
the engine's modules cannot leave the bench behind. Read with ast, nothing imported (bridge
modules need bpy, which the numpy 2 run has not)."""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BENCH_FILES = sorted((ROOT / "bench").glob("*.py"))
PACKAGE = "offset_inspector"


def package_imports(path):
    """(line, module, name) of every `from offset_inspector... import name` in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(PACKAGE):
            for alias in node.names:
                yield node.lineno, node.module, alias.name


def source_of(module):
    """The file of a package module (offset_inspector.a.b: a/b.py or a/b/__init__.py), or None."""
    parts = module.split(".")[1:]
    candidates = [ROOT.joinpath(*parts, "__init__.py")]
    if parts:
        candidates.append(ROOT.joinpath(*parts).with_suffix(".py"))
    return next((path for path in candidates if path.is_file()), None)


def top_level_names(path):
    """Names a module defines or imports at its top level."""
    names = set()
    for node in ast.parse(path.read_text(encoding="utf-8"), str(path)).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


@pytest.mark.parametrize("path", BENCH_FILES, ids=lambda p: p.name)
def test_every_package_name_a_bench_file_imports_exists(path):
    missing = []
    for line, module, name in package_imports(path):
        source = source_of(module)
        if source is None:
            missing.append(f"line {line}: no module {module}")
        elif source_of(f"{module}.{name}") is None and name not in top_level_names(source):
            missing.append(f"line {line}: {module} has no {name}")
    assert not missing, missing


def test_the_check_finds_a_name_that_moved(tmp_path):
    moved = tmp_path / "bench_moved.py"
    moved.write_text("from offset_inspector.core import boundary\n"
                     "from offset_inspector.core.geometry import boundary as found\n")
    lines = list(package_imports(moved))
    assert [source_of(m) is not None for _, m, _ in lines] == [True, True]
    assert "boundary" not in top_level_names(source_of("offset_inspector.core"))
    assert source_of("offset_inspector.core.boundary") is None
    assert source_of("offset_inspector.core.geometry.boundary") is not None
    assert len(BENCH_FILES) >= 8
