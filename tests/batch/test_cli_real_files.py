"""The batch command on real files (issue 16): .bpt input wherever JSON is read, method names in
any case, --help naming the choices, refusals that name the right remedy."""
import numpy as np
import pytest

from offset_inspector.core.formats import bpt, exchange

from ..conftest import TEAPOT
from ..core.geometry.test_boundary import kinked_pair
from ..support import bpt_text
from .test_cli import assert_refused, run


@pytest.fixture
def lid(tmp_path):
    """Two neighbouring patches of the teapot's lid as lid.BPT (the suffix in any case) and
    the same patches as lid.json."""
    patches = bpt.read(TEAPOT)[28:30]
    source = tmp_path / "lid.BPT"
    source.write_text(bpt_text(patches))
    exchange.write(tmp_path / "lid.json", bpt.read(source))
    return source, tmp_path / "lid.json"


def test_the_bpt_writer_of_these_tests_round_trips_the_teapot(tmp_path):
    patches = bpt.read(TEAPOT)
    copy = tmp_path / "teapot.bpt"
    copy.write_text(bpt_text(patches))
    for read, original in zip(bpt.read(copy), patches, strict=True):
        assert read.name == original.name
        np.testing.assert_array_equal(read.points, original.points)


def test_a_bpt_file_is_offset_and_converted_as_its_json_is(lid, tmp_path):
    source, as_json = lid
    outputs = {}
    for name, path in (("bpt", source), ("json", as_json)):
        outputs[name] = tmp_path / f"{name}.offset.json"
        result = run("offset", path, "--method", "ELBER", "--distance", "0.05", "-o",
                     outputs[name])
        assert result.returncode == 0, result.stderr
    from_bpt, from_json = (exchange.read(outputs[n]) for n in ("bpt", "json"))
    assert [e.name for e in from_bpt] == ["lid.00.offset", "lid.01.offset"]
    for a, b in zip(from_bpt, from_json, strict=True):
        np.testing.assert_array_equal(a.points, b.points)
    converted = tmp_path / "converted.json"
    result = run("convert", source, "-o", converted)
    assert result.returncode == 0, result.stderr
    for a, b in zip(exchange.read(converted), exchange.read(as_json), strict=True):
        assert a.name == b.name
        np.testing.assert_array_equal(a.points, b.points)


def test_a_broken_bpt_file_is_refused_in_one_line(tmp_path):
    broken = tmp_path / "cup.bpt"
    broken.write_text("2\n3 3\n0 0 0\n")
    assert_refused(run("offset", broken, "--method", "elber", "--distance", "1", "-o",
                       tmp_path / "o.json"), "cup.bpt", "the file ends")
    assert_refused(run("offset", tmp_path / "none.bpt", "--method", "elber", "--distance", "1",
                       "-o", tmp_path / "o.json"), "none.bpt: no such file")
    assert not (tmp_path / "o.json").exists()


@pytest.mark.parametrize("spelling", ["ELBER", "Elber", " elber "])
def test_a_method_name_in_any_case_is_the_method(lid, tmp_path, spelling):
    _, as_json = lid
    out = tmp_path / "out.json"
    result = run("offset", as_json, "--method", spelling, "--distance", "0.05", "-o", out)
    assert result.returncode == 0, result.stderr
    assert {e.meta["method"] for e in exchange.read(out)} == {"elber"}


def test_help_lists_the_methods_and_the_diagnostics():
    from offset_inspector.core import methods
    from offset_inspector.core.inspection import diagnostics
    for command in ("offset", "diagnose", "render"):
        result = run(command, "--help")
        assert result.returncode == 0 and result.stderr == ""
        assert all(name in result.stdout for name in methods.NAMES), command
    text = run("render", "--help").stdout
    assert all(name.lower() in text for name in diagnostics.ATTRIBUTES)


@pytest.mark.parametrize("method, options, foreign, owner", [
    ("ELBER", ["--grid", "3x3"], "--grid", "--grid is for exact"),
    ("exact", ["--fit", "polygon"], "--fit", "--fit is for elber"),
    ("pair", ["--no-trim"], "--no-trim", "--no-trim is for elber"),
    ("elber", ["--angle-tolerance", "2"], "--angle-tolerance",
     "--angle-tolerance is for pair / farouki / hoschek / independent"),
])
def test_an_option_the_method_does_not_take_names_what_it_takes(lid, tmp_path, method,
                                                                 options, foreign, owner):
    """Issue 16: elber refused --grid listing "progress" (no option of the command) among what
    it takes. The command refuses before reading the input, in the command's own words."""
    from offset_inspector.core import methods
    chosen = methods.method(method.lower())
    result = run("offset", tmp_path / "none.json", "--method", method, "--distance", "1",
                 *options, "-o", tmp_path / "o.json")
    assert_refused(result, f"the {chosen.name} method does not take {foreign}", owner)
    assert "progress" not in result.stderr


def test_pair_on_a_real_crease_names_the_crease_not_the_orientation(tmp_path):
    """Issue 16: pair on a 121 degree crease suggested reversing one surface's orientation."""
    source = tmp_path / "creased.json"
    exchange.write(source, list(kinked_pair(121.0)))
    result = run("offset", source, "--method", "pair", "--distance", "0.1", "-o",
                 tmp_path / "o.json")
    assert_refused(result, "not G1", "a crease of 121 degrees", "elber or independent")
    assert "reverse" not in result.stderr
