"""The construction's data (issue 11): a Cover turned, swapped and written to meta is the same
covering patch turned, with s and t exchanged, and itself again; a BaseMap restricted,
quartered, swapped and mapped into the input patch's (u, v) gives the same base points; a
OneParameterCover turned keeps its (lam, tau)."""
import json

import numpy as np
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods.bastl.bernstein import evaluate_bernstein
from offset_inspector.core.methods.bastl.convolution import BaseMap
from offset_inspector.core.methods.bastl.cover import (Cover, _frame, cover_coordinates,
                                                       sphere_numerators)
from offset_inspector.core.methods.bastl.exact_poles import OneParameterCover, lam_tau
from offset_inspector.core.methods.bastl.normals import _unit
from offset_inspector.core.splines.triangular import QUARTERS, canonical_indices

from .test_congruence import rotation_of

seeds = st.integers(0, 2 ** 32 - 1)
kinds = st.sampled_from(["triangle", "angle"])


def random_cover(seed, kind):
    """A triangle around the origin of the plane (33), or an angle (unit rays, a vertex)."""
    rng = np.random.default_rng(seed)
    pole = _unit(rng.normal(size=3))
    if kind == "triangle":
        angles = np.sort(rng.uniform(0, 2 * np.pi, 3)) + [0, 2.1, 4.2]
        vertices = 0.4 * np.column_stack([np.cos(angles), np.sin(angles)])
        return Cover("triangle", pole, np.array(_frame(pole)), vertices, [1.0, 1.0, 1.0])
    lo = rng.uniform(0, 2 * np.pi)
    hi = lo + rng.uniform(0.3, 2.5)
    vertices = [[np.cos(lo), np.sin(lo)], [np.cos(hi), np.sin(hi)], rng.normal(size=2)]
    return Cover("angle", pole, np.array(_frame(pole)), vertices, [0.0, 0.0, 1.0])


def sphere_points(cover, s, t):
    bn, wb = sphere_numerators(cover)
    return evaluate_bernstein(bn, 2, s, t) / evaluate_bernstein(wb, 2, s, t)[:, None]


def inner_points(rng, count=40):
    s, t = rng.uniform(0.05, 0.9, count), rng.uniform(0.05, 0.9, count)
    keep = s + t < 0.95
    return s[keep], t[keep]


@settings(max_examples=30, deadline=None)
@given(seeds, kinds)
def test_a_rotated_cover_is_the_covering_patch_turned(seed, kind):
    """b of Cover.rotated(R) is R b at every (s, t); the normals R n have the (s, t) of n."""
    cover, rotation = random_cover(seed, kind), rotation_of(seed)
    s, t = inner_points(np.random.default_rng(seed))
    turned = cover.rotated(rotation)
    np.testing.assert_allclose(sphere_points(turned, s, t), sphere_points(cover, s, t) @ rotation.T,
                               atol=1e-12)
    normals = sphere_points(cover, s, t)
    np.testing.assert_allclose(np.column_stack(cover_coordinates(turned, normals @ rotation.T)),
                               np.column_stack([s, t]), atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(seeds, kinds)
def test_a_swapped_cover_exchanges_s_and_t(seed, kind):
    cover = random_cover(seed, kind)
    s, t = inner_points(np.random.default_rng(seed))
    np.testing.assert_allclose(sphere_points(cover.swapped(), t, s), sphere_points(cover, s, t),
                               atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(seeds, kinds)
def test_a_cover_through_json_meta_is_the_same_cover(seed, kind):
    cover = random_cover(seed, kind)
    meta = json.loads(json.dumps(cover.to_meta()))
    assert list(meta) == ["kind", "pole", "frame", "vertices", "omega"]
    again = Cover.from_meta(meta)
    assert again.kind == cover.kind
    for field in ("pole", "frame", "vertices", "omega"):
        np.testing.assert_array_equal(getattr(again, field), getattr(cover, field))


def random_base_map(seed, degree):
    """N_u, N_v, Q of one degree, Q between 1 and 1.5 (its coefficients positive)."""
    rng = np.random.default_rng(seed)
    count = len(canonical_indices(degree))
    return BaseMap(rng.normal(size=count), rng.normal(size=count),
                   1 + 0.5 * rng.uniform(size=count), degree)


def on_triangle(triangle, s, t):
    """The points s T0 + t T1 + (1 - s - t) T2 of a triangle (rows T0, T1, T2)."""
    triangle = np.asarray(triangle, float)
    return (s[:, None] * triangle[0] + t[:, None] * triangle[1]
            + (1 - s - t)[:, None] * triangle[2])


@settings(max_examples=30, deadline=None)
@given(seeds, st.integers(2, 4))
def test_a_base_map_swapped_restricted_and_quartered_gives_the_same_base_points(seed, degree):
    base = random_base_map(seed, degree)
    rng = np.random.default_rng(seed + 1)
    s, t = inner_points(rng)
    u, v = base.parameters(s, t)
    swapped = base.swapped().parameters(t, s)
    np.testing.assert_allclose(np.column_stack(swapped), np.column_stack([u, v]), atol=1e-12)
    triangle = np.array([[0.7, 0.1], [0.2, 0.6], [0.1, 0.05]])
    inside = on_triangle(triangle, s, t)
    np.testing.assert_allclose(np.column_stack(base.restricted(triangle).parameters(s, t)),
                               np.column_stack(base.parameters(*inside.T)), atol=1e-10)
    for number, quarter in enumerate(QUARTERS):
        inside = on_triangle(quarter, s, t)
        np.testing.assert_allclose(np.column_stack(base.quarter(number).parameters(s, t)),
                                   np.column_stack(base.parameters(*inside.T)), atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(seeds, st.integers(2, 4))
def test_a_base_map_in_the_input_patch_is_its_sub_triangle_mapped(seed, degree):
    """in_patch(T): the sub-patch's base point (u', v') as the input patch's
    u' T0 + v' T1 + (1 - u' - v') T2; and the same through its JSON meta."""
    base = random_base_map(seed, degree)
    rng = np.random.default_rng(seed + 2)
    triangle = rng.uniform(0, 1, (3, 2))
    s, t = inner_points(rng)
    mapped = base.in_patch(triangle)
    expected = on_triangle(triangle, *base.parameters(s, t))
    np.testing.assert_allclose(np.column_stack(mapped.parameters(s, t)), expected, atol=1e-10)
    again = BaseMap.from_meta(json.loads(json.dumps(mapped.to_meta())))
    np.testing.assert_array_equal(np.column_stack(again.parameters(s, t)),
                                  np.column_stack(mapped.parameters(s, t)))


@settings(max_examples=20, deadline=None)
@given(seeds)
def test_a_rotated_one_parameter_cover_keeps_its_lam_tau(seed):
    """|m0 + sigma m1| is kept by a rotation, so (lam, tau) of every (u, v) is too; the meta
    round trip keeps the cover."""
    rng = np.random.default_rng(seed)
    alpha, beta = _unit(rng.normal(size=2))
    cover = OneParameterCover(rng.normal(size=(3, 2)), (float(alpha), float(beta)),
                              rng.normal(size=3), rng.normal(size=3), [0.0, 0.0, 1.0])
    u, v = rng.uniform(0, 0.5, 30), rng.uniform(0, 0.5, 30)
    turned = cover.rotated(rotation_of(seed))
    np.testing.assert_allclose(np.column_stack(lam_tau(turned.form, u, v)),
                               np.column_stack(lam_tau(cover.form, u, v)), atol=1e-12)
    np.testing.assert_allclose(turned.m0, rotation_of(seed) @ cover.m0, atol=1e-15)
    again = OneParameterCover.from_meta(json.loads(json.dumps(cover.to_meta())))
    assert again.profile == cover.profile and again.kind == "one-parameter normal"
    for field in ("triangle", "m0", "m1", "factor"):
        np.testing.assert_array_equal(getattr(again, field), getattr(cover, field))
