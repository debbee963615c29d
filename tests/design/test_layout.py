"""The layering of docs/DESIGN.md's Layout, checked on the source (ast: nothing is imported).

Every .py file of the extension (the repository root without tests/, bench/, tools/, docs/)
is a module named by its path (`batch.cli`, `core.offset`, `registration`, `__main__`); every
import in it, at module level or inside a function, is an edge to the module it names
(`from ..bridge import render` -> bridge.render, `from .inputs import say` -> batch.inputs).
Below the root nothing imports upward: core imports only core (numpy and the standard library
besides, never bpy), bridge only core and bridge, batch core, bridge and batch, operators and ui
core, bridge and their own folder. Inside core the sub-packages are layered too (CORE_ALLOWED):
splines at the bottom, geometry, formats and models on splines, inspection on those, methods on
splines and geometry, the entry core.offset on methods; core.errors below everything; each
paper's folder under core.methods (elber, satoh, bastl) imports no other paper's folder. No
module reaches, through any chain of imports, back to itself.
"""
import ast
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKAGE = "offset_inspector"  # what __main__.py and the tests load the root as
NOT_SHIPPED = {"tests", "bench", "tools", "docs", "dist", "build", "wheels", "demo_out"}

# folder -> the folders its modules may import from (the root's modules: anything)
ALLOWED = {
    "core": {"core"},
    "bridge": {"core", "bridge"},
    "batch": {"core", "bridge", "batch"},
    "operators": {"core", "bridge", "operators"},
    "ui": {"core", "bridge", "ui"},
}
# (importing folder, imported folder): imports the layering does not want yet, each one that
# is still there listed with why (test_every_known_exception_is_still_needed drops the rest)
# (none since issue 11: the options the operators and the panel share are bridge.operator_options,
# the last result bridge.last_result)
KNOWN_EXCEPTIONS = set()
# core's layers (docs/DESIGN.md, Layout): layer -> the other layers its modules may import (each
# its own layer besides, and core.errors, the one exception, below all of them)
CORE_ALLOWED = {
    "core.errors": set(),
    "core.splines": set(),
    "core.geometry": {"core.splines"},
    "core.formats": {"core.splines"},
    "core.models": {"core.splines"},
    "core.inspection": {"core.splines", "core.geometry", "core.formats"},
    "core.methods": {"core.splines", "core.geometry"},
    "core.offset": {"core.splines", "core.methods"},
    "core": set(),  # core/__init__.py: a docstring
}
# the papers' folders under core.methods: each imports only itself and core.methods.fitting (the
# tools they share); the registry (core.methods, its __init__) imports every one
PAPERS = ("core.methods.elber", "core.methods.satoh", "core.methods.bastl")
# absolute imports core may make besides the standard library's
CORE_THIRD_PARTY = {"numpy"}
# the CAD readers (issue 12) and the bundled library each reads its files with, imported inside
# their functions only: importing core never needs them
CORE_READERS = {"core.formats.iges": {"pyiges"}, "core.formats.rhino": {"rhino3dm"}}


def module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def package_files():
    """{module name: path} of every .py file of the extension."""
    files = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT).parts
        if parts[0] in NOT_SHIPPED or any(p.startswith(".") or p == "__pycache__" for p in parts):
            continue
        files[module_name(path)] = path
    return files


FILES = package_files()
PACKAGES = {name for name, path in FILES.items() if path.name == "__init__.py"}


def folder_of(module):
    """The top folder of a module ("core", "batch", ...), "" for the root's own files."""
    return module.split(".")[0] if "." in module or module in ALLOWED else ""


def imports(module, source=None):
    """[(line, imported module, names, absolute name)] of every import statement anywhere in
    the module (function bodies too; its file, or the source text given): imports_of each
    node."""
    source = FILES[module].read_text(encoding="utf-8") if source is None else source
    tree = ast.parse(source, str(FILES.get(module, module)))
    return [found for node in ast.walk(tree) for found in imports_of(module, node)]


def imports_of(module, node):
    """[(line, imported module, names, absolute name)] of one ast node ([] for no import). A
    relative (or offset_inspector.) import gives the module it names inside the package (for
    `from X import a` the submodule X.a where there is one, else X) and absolute name None; an
    absolute one outside the package gives None and the name it imports."""
    if isinstance(node, ast.Import):
        found = []
        for alias in node.names:
            inside = alias.name == PACKAGE or alias.name.startswith(PACKAGE + ".")
            found.append((node.lineno, alias.name[len(PACKAGE) + 1:] if inside else None, (),
                          None if inside else alias.name))
        return found
    if not isinstance(node, ast.ImportFrom):
        return []
    if node.level:
        base = module.split(".") if module else []
        base = base if module in PACKAGES else base[:-1]  # the module's package
        base = base[:len(base) - (node.level - 1)]
        target = ".".join(base + (node.module.split(".") if node.module else []))
    elif node.module == PACKAGE or node.module.startswith(PACKAGE + "."):
        target = node.module[len(PACKAGE) + 1:]
    else:
        return [(node.lineno, None, (), node.module)]
    found = []
    for alias in node.names:
        sub = f"{target}.{alias.name}" if target else alias.name
        found.append((node.lineno, sub if sub in FILES else target, (alias.name,), None))
    return found


def graph():
    """{module: {imported module}} inside the package."""
    return {module: {target for _, target, _, _ in imports(module) if target is not None}
            for module in FILES}


def cycles(edges):
    """The strongly connected components of more than one module (or one importing itself),
    each sorted (Tarjan's algorithm, iterative)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1 or node in edges.get(node, ()):
                    found.append(sorted(component))
    return found


def core_layer(module):
    """The layer of a core module: core.errors, core.offset, core.<sub-package> or core."""
    return ".".join(module.split(".")[:2])


def paper_of(module):
    return next((paper for paper in PAPERS if module == paper or module.startswith(paper + ".")),
                None)


def core_violations(sources=None):
    """["module:line imports target"] of the core imports CORE_ALLOWED or PAPERS forbid (in
    every core file, or in the {module: source text} given)."""
    found = []
    sources = sources or {m: None for m in FILES if folder_of(m) == "core"}
    for module, source in sources.items():
        layer = core_layer(module)
        for line, target, _, _ in imports(module, source):
            if target is None or folder_of(target) != "core":
                continue  # outside core: test_nothing_imports_upward's business
            imported = core_layer(target)
            allowed = {layer, "core.errors"} | CORE_ALLOWED.get(layer, set())
            paper, their = paper_of(module), paper_of(target)
            if imported not in allowed or (their not in (None, paper) and module != "core.methods"):
                found.append(f"{module}:{line} imports {target}")
    return found


def layer_violations():
    """{(importing folder, imported folder): ["module:line imports target"]} of the imports
    ALLOWED does not allow."""
    found = {}
    for module in FILES:
        folder = folder_of(module)
        if folder not in ALLOWED:
            continue  # the root (registration, __init__, __main__) ties everything together
        for line, target, _, _ in imports(module):
            if target is None:
                continue
            imported = folder_of(target) or target
            if imported not in ALLOWED[folder]:
                found.setdefault((folder, imported), []).append(f"{module}:{line} imports {target}")
    return found


# ---------------------------------------------------------------- the tests

def test_every_module_is_found_and_parses():
    assert {"core.offset", "bridge.render", "bridge.shell_objects", "batch.cli", "batch.inputs",
            "batch.inspect", "batch.demo", "operators.shell_preview", "ui.panel",
            "registration", "__main__", ""} <= set(FILES)
    for module in FILES:
        imports(module)


def test_the_graph_sees_function_level_imports():
    edges = graph()
    assert "batch.inspect" in edges["batch.cli"]  # imported inside run_inspection
    assert "bridge.nurbs_read" in edges["batch.inputs"]  # inside blend_entities
    assert "batch.cli" in edges["__main__"]  # `from offset_inspector.batch import cli`


def test_the_cycle_finder_finds_cycles():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"a"}}) == [["a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


# none since issue 11's bastl/ split (offset_patch, the method's dispatch in exact_offset, sits
# above both the machinery of Algorithms 1-3 and the pole constructions in exact_poles)
KNOWN_CYCLES = []


def test_no_import_cycles():
    assert cycles(graph()) == KNOWN_CYCLES


@pytest.mark.parametrize("folder", sorted(ALLOWED))
def test_nothing_imports_upward(folder):
    found = {pair: lines for pair, lines in layer_violations().items()
             if pair[0] == folder and pair not in KNOWN_EXCEPTIONS}
    assert not found, found


def test_every_core_module_is_in_a_layer():
    layers = {core_layer(m) for m in FILES if folder_of(m) == "core"}
    assert layers <= set(CORE_ALLOWED), layers - set(CORE_ALLOWED)
    assert {paper_of(m) for m in FILES if m.startswith("core.methods.")} - {None} == set(PAPERS)


def test_core_layers_import_downwards_only():
    assert not core_violations(), core_violations()


def test_the_core_layers_are_checked():
    """The checker sees a layer importing from above and one paper's folder using another's."""
    assert core_violations({"core.splines.probe": "from ..geometry import nearest\n",
                            "core.methods.satoh.probe": "from ..elber import elber\n",
                            "core.methods.probe": "from .satoh import pair\n",
                            "core.inspection.probe": "from ..methods import fitting\n"}) == [
        "core.splines.probe:1 imports core.geometry.nearest",
        "core.methods.satoh.probe:1 imports core.methods.elber.elber",
        "core.methods.probe:1 imports core.methods.satoh.pair",
        "core.inspection.probe:1 imports core.methods.fitting"]


def test_every_known_exception_is_still_needed():
    assert KNOWN_EXCEPTIONS <= set(layer_violations()), \
        f"no longer imported: drop it from KNOWN_EXCEPTIONS: " \
        f"{KNOWN_EXCEPTIONS - set(layer_violations())}"


def test_core_imports_only_numpy_and_the_standard_library():
    for module in (m for m in FILES if folder_of(m) == "core"):
        for line, target, _, absolute in imports(module):
            if absolute is not None:
                top = absolute.split(".")[0]
                assert top in sys.stdlib_module_names or top in CORE_THIRD_PARTY \
                    or top in CORE_READERS.get(module, ()), f"{module}:{line} imports {absolute}"


def test_cad_readers_import_their_library_when_they_run():
    for module, libraries in CORE_READERS.items():
        if module not in FILES:
            continue
        tree = ast.parse(FILES[module].read_text(encoding="utf-8"))
        top_level = {found[3].split(".")[0] for node in tree.body
                     for found in imports_of(module, node) if found[3]}
        assert not top_level & libraries, f"{module} imports {top_level & libraries} at import"


def test_inside_the_package_every_import_is_relative():
    """Blender loads the extension as bl_ext.<repo>.offset_inspector: only __main__.py (run as
    a script, it loads the root as offset_inspector) names the package."""
    for module in (m for m in FILES if m != "__main__"):
        tree = ast.parse(FILES[module].read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            named = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
            assert all(name.split(".")[0] != PACKAGE for name in named), \
                f"{module}:{node.lineno} imports {named}"

