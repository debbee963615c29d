"""`python <repo> offset IN.json --method farouki|hoschek|independent ...` end to end."""
import pytest

from offset_inspector.core.formats import exchange
from offset_inspector.core.models import models

from .test_cli import assert_refused, run


@pytest.mark.parametrize("method", ["farouki", "hoschek", "independent"])
def test_baseline_offsets_of_the_bottle_carry_error_gap_and_crease(tmp_path, method):
    source, out = tmp_path / "bottle.json", tmp_path / "out.json"
    exchange.write(source, models.bottle())
    result = run("offset", source, "--method", method, "--distance", "5", "--tolerance", "0.1",
                 "--angle-tolerance", "1", "-o", out)
    assert result.returncode == 0, result.stderr
    written = exchange.read(out)
    assert [e.name for e in written] == ["Body.offset", "Shoulder.offset"]
    for entity in written:
        assert entity.meta["method"] == method and 0 < entity.meta["max_error"] <= 0.1
        assert entity.degree == (3, 3)
        for key in ("max_gap", "max_crease_deg", "max_error"):
            assert f"{key}={entity.meta[key]}" in result.stdout
    assert written[0].meta["max_crease_deg"] > 1e-5  # each baseline creases on the bottle


def test_an_option_a_baseline_does_not_take_is_refused(tmp_path):
    source, out = tmp_path / "bottle.json", tmp_path / "out.json"
    exchange.write(source, models.bottle())
    assert_refused(run("offset", source, "--method", "farouki", "--distance", "5",
                       "--fit", "polygon", "-o", out),
                   "the farouki method does not take --fit", "--fit is for elber")
    assert not out.exists()
