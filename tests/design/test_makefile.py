"""`make test` lints first, then runs every test exactly once per environment: the folders
test-core and test-blender give pytest are, together, every folder under tests/ that holds test
files, none of them twice; test-numpy2 runs test-core's folders again under numpy 2."""
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAKEFILE = (ROOT / "Makefile").read_text(encoding="utf-8")


def pytest_folders(target):
    """The tests/ folders the pytest commands of a Makefile target's recipe name."""
    recipe = re.search(rf"^{re.escape(target)}:.*\n((?:\t.*\n)+)", MAKEFILE, re.M)
    assert recipe, f"Makefile has no target {target}"
    commands = re.findall(r"-m pytest ((?:tests/[\w/]+\s+)+)", recipe.group(1))
    assert commands, f"{target} runs no pytest on tests/"
    return [folder for command in commands for folder in command.split()]


def test_make_test_runs_every_test_folder_once():
    assert re.search(r"^test: lint test-core test-numpy2 test-blender$", MAKEFILE, re.M)
    named = pytest_folders("test-core") + pytest_folders("test-blender")
    assert len(named) == len(set(named)), named
    for a in named:  # no folder inside another one (its tests would run twice)
        assert not any(b != a and b.startswith(a + "/") for b in named), named
    holding = {path.relative_to(ROOT).parts[:2] for path in (ROOT / "tests").rglob("test_*.py")}
    assert {"/".join(parts) for parts in holding} == set(named)


def test_the_numpy_2_run_covers_the_engine_tests():
    assert pytest_folders("test-numpy2") == pytest_folders("test-core")
    recipe = re.search(r"^\$\(NUMPY2_VENV\)/.installed:.*\n((?:\t.*\n)+)", MAKEFILE, re.M)
    assert recipe and "numpy==$(NUMPY2)" in recipe.group(1)
    assert re.search(r"^NUMPY2 := 2\.[\d.]+$", MAKEFILE, re.M)


def test_make_lint_runs_the_pinned_ruff_on_the_repository():
    recipe = re.search(r"^lint:.*\n((?:\t.*\n)+)", MAKEFILE, re.M)
    assert recipe and "-m ruff check ." in recipe.group(1)
    pins = (ROOT / "requirements-dev.txt").read_text(encoding="utf-8").splitlines()
    assert any(re.fullmatch(r"ruff==[\d.]+", line) for line in pins)
    assert (ROOT / "ruff.toml").exists()
