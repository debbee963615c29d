"""meta["source"] of offset results is the list of the input entities' names (docs/DESIGN.md, JSON
exchange format) for every method, and exchange.source_names reads it; an exchange file
written before sources were lists (one plain name) still finds its base for the offset error."""
import numpy as np
import pytest

from offset_inspector.core import offset
from offset_inspector.core.formats import exchange
from offset_inspector.core.inspection import diagnostics
from offset_inspector.core.errors import InputError

from ..geometry.test_boundary import bicubic, split_at_knot
from .bastl.test_exact_offset import example2

DISTANCE, TOLERANCE = -0.5, 0.05  # the cut bicubic's smallest curvature radius is 1.5
SURFACE_METHODS = ("elber", "pair", "farouki", "hoschek", "independent")


@pytest.fixture(scope="module")
def pair():
    """Two B-spline surfaces joining along a cut knot line (C2, hence G1: the pair method's
    input) and each method's offsets of them."""
    sources = split_at_knot(bicubic(np.random.default_rng(2)), 0.4)
    return sources, {method: offset.offset(sources, method, DISTANCE, TOLERANCE)
                     for method in SURFACE_METHODS}


@pytest.mark.parametrize("method", SURFACE_METHODS)
def test_every_surface_method_names_its_source_in_a_list(pair, method):
    sources, results = pair
    assert [r.meta["source"] for r in results[method]] == [[s.name] for s in sources]
    assert [exchange.source_names(r) for r in results[method]] == [[s.name] for s in sources]


def test_exact_pieces_name_their_triangular_patch_in_a_list():
    patch = example2()
    pieces = offset.offset([patch], "exact", 0.2)
    assert pieces and all(p.meta["source"] == ["example2"] for p in pieces)


def as_old_file(entities, tmp_path):
    """The entities written to an exchange file whose offset results name their base by one
    plain string (as files were written before sources became lists), read back."""
    path = tmp_path / "old.json"
    exchange.write(path, entities)
    text = path.read_text()
    for entity in entities:
        if "method" in entity.meta:
            (name,) = entity.meta["source"]
            text = text.replace(f'"source": ["{name}"]', f'"source": "{name}"', 1)
    path.write_text(text)
    return exchange.read(path)


def test_an_old_file_with_a_plain_string_source_finds_its_base(pair, tmp_path):
    sources, results = pair
    entities = sources + results["elber"]
    old = as_old_file(entities, tmp_path)
    assert [e.meta.get("source") for e in old[2:]] == [s.name for s in sources]  # strings
    bases = {e.name: e for e in old[:2]}
    assert [diagnostics.base_of(r, bases) for r in old[2:]] == old[:2]
    # the offset error |A(u, v) - (S + d N)(u, v)| of the old file's results is the one of the
    # results themselves (the file keeps every double), and it needs the right base: measured
    # against the other surface it is of the size of the model
    error = diagnostics.inspect("OFFSET_ERROR", diagnostics.inspection_mesh(results["elber"]),
                                bases={s.name: s for s in sources})["oi_offset_error"]
    read = diagnostics.inspect("OFFSET_ERROR", diagnostics.inspection_mesh(old[2:]),
                               bases=bases)["oi_offset_error"]
    assert np.array_equal(read, error) and 0 < read.max() < abs(DISTANCE)
    swapped = diagnostics.inspect("OFFSET_ERROR", diagnostics.inspection_mesh(old[2:]),
                                  bases=dict(zip(bases, reversed(old[:2]))))["oi_offset_error"]
    assert swapped.max() > 10 * read.max()


def test_a_source_that_is_no_list_of_names_is_refused(pair):
    result = pair[1]["elber"][0]
    broken = type(result)(result.degree, result.knots, result.points, result.weights,
                          name="broken", meta=dict(result.meta, source=3))
    with pytest.raises(InputError, match="broken: meta 'source' must be a list"):
        diagnostics.base_of(broken, {})
