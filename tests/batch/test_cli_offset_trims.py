"""Offsets carry their base surfaces' trims (core.offset.carry_trims, one place for every
method): the methods that keep the base's parameter domain (elber and the baselines) give
their results the base's loops exactly and say `trims_from_source: true`; pair and exact say
the trims were not carried and why. Through the batch command (a rhino3dm .3dm disc, the bottle
with trims written to JSON) and through core.offset itself for every method."""
import numpy as np
import pytest
import rhino3dm as r

from offset_inspector.core import methods, offset
from offset_inspector.core.formats import exchange, iges, rhino
from offset_inspector.core.models import models

from ..support import run_command


def same_loops(a, b):
    assert len(a) == len(b)
    for la, lb in zip(a, b, strict=True):
        assert len(la) == len(lb)
        for ca, cb in zip(la, lb, strict=True):
            assert ca.degree == cb.degree and np.array_equal(ca.knots, cb.knots)
            assert np.array_equal(ca.points, cb.points)
            assert (ca.weights is None) == (cb.weights is None)


@pytest.fixture(scope="module")
def disc(tmp_path_factory):
    """A .3dm written by rhino3dm: a plane face trimmed by a circle, and a sphere."""
    path = tmp_path_factory.mktemp("rhino") / "disc.3dm"
    model = r.File3dm()
    circle = r.NurbsCurve.CreateFromCircle(r.Circle(r.Point3d(0.5, 0.5, 0), 0.25))
    model.Objects.Add(r.Brep.CreateTrimmedPlane(r.Plane.WorldXY(), circle))
    model.Objects.Add(r.Sphere(r.Point3d(1, 2, 3), 2.0).ToNurbsSurface())
    assert model.Write(str(path), 8)
    entities, _ = rhino.read(path)
    return path, entities


def trimmed_bottle():
    """The bottle's two surfaces, each trimmed by its own domain's boundary (counter-clockwise)."""
    surfaces = models.bottle()
    for surface in surfaces:
        surface.trims = [iges.boundary_loop(surface.domain)]
    return surfaces


def test_elber_keeps_the_trims_of_a_cad_file(tmp_path, disc):
    path, entities = disc
    out = tmp_path / "offset.json"
    result = run_command("offset", path, "--method", "elber", "--distance", "0.05", "-o", out)
    assert result.returncode == 0, result.stderr
    face, sphere = exchange.read(out)
    assert face.meta["trims_from_source"] is True and "trims_not_carried" not in face.meta
    same_loops(entities[0].trims, face.trims)
    assert face.domain == entities[0].domain
    assert "trims_from_source" not in sphere.meta and not getattr(sphere, "trims", None)


def test_pair_says_the_trims_are_not_carried(tmp_path):
    source = tmp_path / "bottle.json"
    exchange.write(source, trimmed_bottle())
    out = tmp_path / "pair.json"
    result = run_command("offset", source, "--method", "pair", "--distance", "0.05", "-o", out)
    assert result.returncode == 0, result.stderr
    results = exchange.read(out)
    assert len(results) == 2
    for entity in results:
        assert entity.meta["trims_from_source"] is False and not getattr(entity, "trims", None)
        assert "pair method does not keep the base surface's parameter domain" in \
            entity.meta["trims_not_carried"]


@pytest.mark.parametrize("method", methods.KEEPS_DOMAIN)
def test_every_domain_keeping_method_carries_the_trims(method):
    bottle = trimmed_bottle()
    results = offset.offset(bottle, method, 0.05)
    by_source = {exchange.source_names(e)[0]: e for e in results}
    for surface in bottle:
        result = by_source[surface.name]
        assert result.meta["trims_from_source"] is True
        assert result.domain == surface.domain
        same_loops(surface.trims, result.trims)
    exchange.loads(exchange.dumps(results))  # the loops are valid on the results


def test_exact_says_the_trims_are_not_carried(disc):
    _, entities = disc
    results = offset.offset(entities[:1], "exact", 0.05)
    assert results and all(e.meta["trims_from_source"] is False for e in results)
    assert all("exact method" in e.meta["trims_not_carried"] for e in results)


def test_a_result_off_the_base_s_domain_is_not_given_its_trims():
    bottle = trimmed_bottle()
    results = offset.offset(bottle[:1], "elber", 0.05)
    moved = results[0]
    moved.knots = tuple(k + 1.0 for k in moved.knots)  # (as a method changing the domain would)
    carried = offset.carry_trims(bottle[:1], [moved], "elber")[0]
    assert carried.meta["trims_from_source"] is False
    assert "parameter domain" in carried.meta["trims_not_carried"]
