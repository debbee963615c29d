"""The methods' notes live in docs/methods/*.md, their modules' docstrings stay short (issue 11).

Every module under core/methods has a docstring of one paragraph of at most MAX_LINES lines
with a `Paper:` line (the paper's section, algorithm or equations it implements) and the path
of its notes; each folder of core/methods (one per paper) has its notes docs/methods/<folder>.md
and each loose module (fitting.py) docs/methods/<module>.md, naming every module it covers.
Read with ast: nothing is imported.
"""
import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
METHODS = ROOT / "core" / "methods"
NOTES = ROOT / "docs" / "methods"
# one paragraph of a few lines, the Paper: line and the notes' path: the long prose is the notes'
MAX_LINES = 8
MODULES = sorted(METHODS.rglob("*.py"))


def notes_of(path):
    """The notes file of a module: its paper folder's, or its own for a loose module (None for
    the registry, core/methods/__init__.py, whose entries point to every notes file)."""
    relative = path.relative_to(METHODS)
    if len(relative.parts) > 1:
        return NOTES / f"{relative.parts[0]}.md"
    return None if path.name == "__init__.py" else NOTES / f"{path.stem}.md"


def docstring_problems(source, notes=None):
    """[problem] of a module's docstring: missing, longer than MAX_LINES lines, more than one
    paragraph, no `Paper:` line, or not naming its notes file (docs/methods/<name>.md)."""
    docstring = ast.get_docstring(ast.parse(source))
    if not docstring:
        return ["no module docstring"]
    lines = docstring.strip().splitlines()
    problems = []
    if len(lines) > MAX_LINES:
        problems.append(f"{len(lines)} lines (at most {MAX_LINES}: the prose goes to the notes)")
    if any(not line.strip() for line in lines):
        problems.append("more than one paragraph")
    if not any(line.startswith("Paper: ") for line in lines):
        problems.append("no 'Paper:' line")
    if notes is not None and f"docs/methods/{notes.name}" not in docstring:
        problems.append(f"does not point to docs/methods/{notes.name}")
    return problems


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(METHODS)))
def test_each_method_module_has_a_short_docstring_with_its_paper(path):
    assert not docstring_problems(path.read_text(encoding="utf-8"), notes_of(path))


def test_the_docstring_check_sees_long_prose_and_a_missing_paper():
    short = '"""What it does.\nPaper: Someone, Eq. 1. Notes: docs/methods/x.md.\n"""\n'
    assert docstring_problems(short, NOTES / "x.md") == []
    long = '"""What it does.\n\n' + "More.\n" * MAX_LINES + 'Paper: Someone.\n"""\n'
    assert docstring_problems(long) == [f"{MAX_LINES + 3} lines (at most {MAX_LINES}: the prose "
                                        "goes to the notes)", "more than one paragraph"]
    assert docstring_problems('"""What it does."""\n', NOTES / "x.md") == [
        "no 'Paper:' line", "does not point to docs/methods/x.md"]
    assert docstring_problems("import numpy\n") == ["no module docstring"]


def test_the_notes_exist_and_name_every_module_they_cover():
    covered = {}
    for path in MODULES:
        if notes_of(path) is not None:
            covered.setdefault(notes_of(path), []).append(path.name)
    assert {notes.name for notes in covered} >= {"elber.md", "satoh.md", "bastl.md", "fitting.md"}
    for notes, names in covered.items():
        assert notes.is_file(), notes
        text = notes.read_text(encoding="utf-8")
        assert text.startswith("# ") and "\nPaper: " in text, notes.name
        assert [name for name in names if f"`{name}`" not in text] == [], notes.name


def test_no_notes_file_without_its_modules():
    expected = {notes_of(path) for path in MODULES} - {None}
    assert set(NOTES.glob("*.md")) == expected
