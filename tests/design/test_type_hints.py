"""Every public function of core has type hints on its parameters and its return (issue 11).

Public: a module-level function, or a method of a module-level class, whose name has no leading
underscore (`__init__` counts: it returns None); functions nested in others and the methods of
private classes do not. The first parameter of a method (self, cls) needs none. The arrays are
named by the aliases of core/splines/types.py (numpy's ndarray, each with its meaning). Read
with ast: nothing is imported.
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORE = ROOT / "core"
TYPES = CORE / "splines" / "types.py"
# folders of core (relative to the repository) left without hints, each with why; a folder that
# needs its exception no more fails test_every_exception_is_still_needed
EXCEPTIONS: dict[str, str] = {}


def excepted(path):
    relative = path.relative_to(ROOT).as_posix()
    return any(relative == folder or relative.startswith(folder + "/") for folder in EXCEPTIONS)


def public_functions(tree):
    """[(qualified name, function node, is a method)] of a module's public functions."""
    found = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            if not node.name.startswith("_"):
                found.append((node.name, node, False))
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for member in node.body:
                if (isinstance(member, (ast.FunctionDef, ast.AsyncFunctionDef))
                        and (not member.name.startswith("_") or member.name == "__init__")):
                    found.append((f"{node.name}.{member.name}", member, True))
    return found


def missing_hints(source):
    """["name: what is missing"] of the public functions of a module's source without full
    hints."""
    missing = []
    for name, node, is_method in public_functions(ast.parse(source)):
        args = node.args
        parameters = args.posonlyargs + args.args
        static = any(isinstance(d, ast.Name) and d.id == "staticmethod"
                     for d in node.decorator_list)
        if is_method and not static and parameters:
            parameters = parameters[1:]  # self / cls
        parameters += [args.vararg] * (args.vararg is not None) + args.kwonlyargs
        parameters += [args.kwarg] * (args.kwarg is not None)
        bare = [a.arg for a in parameters if a.annotation is None]
        if bare:
            missing.append(f"{name}: parameters {', '.join(bare)}")
        if node.returns is None:
            missing.append(f"{name}: return")
    return missing


def core_modules():
    return sorted(p for p in CORE.rglob("*.py") if "__pycache__" not in p.parts)


@pytest.mark.parametrize("path", [p for p in core_modules() if not excepted(p)],
                         ids=lambda p: p.relative_to(CORE).as_posix())
def test_public_functions_have_type_hints(path):
    assert missing_hints(path.read_text(encoding="utf-8")) == []


def test_the_check_sees_a_missing_hint():
    source = ("def f(a: int, b, *rest, key=None) -> int:\n    return a\n\n\n"
              "def _private(a):\n    return a\n\n\n"
              "class Thing:\n"
              "    def __init__(self, size: int):\n        self.size = size\n\n"
              "    @staticmethod\n    def make(size) -> 'Thing':\n        return Thing(size)\n\n"
              "    def _helper(self, x):\n        return x\n\n\n"
              "class _Hidden:\n    def run(self, x):\n        return x\n")
    assert missing_hints(source) == ["f: parameters b, rest, key", "Thing.__init__: return",
                                     "Thing.make: parameters size"]
    assert missing_hints("def g(x: float) -> float:\n    return x\n") == []


def test_every_exception_is_still_needed():
    for folder, why in EXCEPTIONS.items():
        paths = [p for p in core_modules() if excepted(p) and
                 p.relative_to(ROOT).as_posix().startswith(folder)]
        assert paths, f"{folder}: no such folder"
        assert any(missing_hints(p.read_text(encoding="utf-8")) for p in paths), (
            f"{folder} has its hints now: drop it from EXCEPTIONS ({why})")


def test_every_array_alias_says_what_it_holds():
    """Each alias of core/splines/types.py is one assignment with a comment of its meaning."""
    tree = ast.parse(TYPES.read_text(encoding="utf-8"))
    lines = TYPES.read_text(encoding="utf-8").splitlines()
    aliases = [node for node in tree.body if isinstance(node, ast.Assign)]
    assert len(aliases) >= 8
    for node in aliases:
        assert "  # " in lines[node.lineno - 1], f"{node.targets[0].id}: no meaning given"
