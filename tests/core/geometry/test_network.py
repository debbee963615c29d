"""The G1 network of a model (core.geometry.network, issue 17): every common boundary (the
teapot's tubes join along two edges), G1 or crease, the C1-after-reparameterisation relation,
poles, corners with their valence, and the grid components rebuilding a surface cut into a grid
of patches whatever the patches' flips and swaps."""
import functools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.errors import InputError
from offset_inspector.core.formats import bpt
from offset_inspector.core.geometry import network as nw
from offset_inspector.core.splines import bezier
from offset_inspector.core.splines.bspline import BSplineSurface
from offset_inspector.core.models.models import uniform_clamped_knots

from ...conftest import TEAPOT

ANGLE = 1.0


@functools.lru_cache(maxsize=None)
def teapot():
    surfaces = bpt.read(TEAPOT)
    return surfaces, nw.network(surfaces, ANGLE)


def patch(net, name):
    net = np.asarray(net, dtype=float)
    knots = [uniform_clamped_knots(n, n - 1) for n in net.shape[:2]]  # Bezier
    return BSplineSurface((net.shape[0] - 1, net.shape[1] - 1), knots, net, name=name)


def cut(net, cuts, direction):
    """The Bezier net cut at the parameters `cuts` (increasing, in (0, 1)) along direction:
    the pieces' nets, each on [0, 1] (de Casteljau, bezier.split_patch)."""
    pieces, done = [], 0.0
    for value in cuts:
        left, net = bezier.split_patch(net, (value - done) / (1.0 - done), direction)
        pieces.append(left)
        done = value
    return pieces + [net]


def height_net(rng):
    """A bicubic Bezier net of a height field over the unit square (no fold, no pole)."""
    s = np.linspace(0.0, 1.0, 4)
    x, y = np.meshgrid(s, s, indexing="ij")
    return np.stack([x, y, 0.3 * rng.uniform(-1, 1, (4, 4))], axis=-1)


def cut_grid(net, u_cuts, v_cuts, changes=None):
    """The patches of a net cut at u_cuts x v_cuts, patch (r, c) at index r * len(columns) + c,
    with changes[index] = (reverse u, reverse v, swap u and v) applied to its net."""
    patches, origin = [], []
    for r, column in enumerate(cut(net, u_cuts, 0)):
        for c, piece in enumerate(cut(column, v_cuts, 1)):
            flip_u, flip_v, swap = (changes or {}).get(len(patches), (False, False, False))
            if flip_u:
                piece = piece[::-1]
            if flip_v:
                piece = piece[:, ::-1]
            if swap:
                piece = np.swapaxes(piece, 0, 1)
            patches.append(patch(piece, f"p{r}{c}"))
            origin.append((r, c, flip_u, flip_v, swap))
    return patches, origin


def facing_edge(placement, axis, side):
    """The local edge of a placed surface that lies on its cell's side `side` of grid axis."""
    direction = placement.axes.index(axis)
    return (direction, side ^ int(placement.flips[direction]))


def grid_neighbours(component):
    """{frozenset of the two (surface, edge)}: the edges the placement puts face to face
    (cells next to each other on an axis, round the ring where it is periodic)."""
    by_cell = {p.cell: s for s, p in component.placements.items()}
    found = set()
    for s, p in component.placements.items():
        for axis in (0, 1):
            cell = list(p.cell)
            cell[axis] += 1
            if component.periodic[axis]:
                cell[axis] %= component.shape[axis]
            other = by_cell.get(tuple(cell))
            if other is not None:
                found.add(frozenset({(s, facing_edge(p, axis, 1)),
                                     (other, facing_edge(component.placements[other], axis, 0))}))
    return found


def boundary_keys(net, indices):
    return {frozenset({(net.boundaries[i].a, net.boundaries[i].common.edge_a),
                       (net.boundaries[i].b, net.boundaries[i].common.edge_b)}) for i in indices}


# ---------------------------------------------------------------- the teapot

def test_the_teapot_s_boundaries_are_all_found_g1_and_c1_after_reparameterisation():
    surfaces, net = teapot()
    pairs = [(b.a, b.b) for b in net.boundaries]
    assert len(pairs) == 52  # 48 pairs of patches, the 4 tube pairs twice
    doubled = sorted({p for p in pairs if pairs.count(p) == 2})
    names = [(surfaces[a].name, surfaces[b].name) for a, b in doubled]
    assert names == [("teapot.12", "teapot.13"), ("teapot.14", "teapot.15"),
                     ("teapot.16", "teapot.17"), ("teapot.18", "teapot.19")]
    for a, b in doubled:  # joined along both u edges
        edges = {(x.common.edge_a, x.common.edge_b) for x in net.boundaries if (x.a, x.b) == (a, b)}
        assert edges == {((0, 0), (0, 1)), ((0, 1), (0, 0))}
    assert all(b.g1 and b.c1_after_reparameterisation for b in net.boundaries)
    assert max(b.gamma for b in net.boundaries) < 1e-12
    alphas = sorted({round(b.alpha, 9) for b in net.boundaries})
    assert alphas == [0.25, 1.0, 4.0]


def test_the_teapot_s_poles_and_corners():
    surfaces, net = teapot()
    poles = [c for c in net.corners if c.pole]
    assert sorted(round(float(c.point[2]), 6) for c in poles) == [0.0, 3.15]  # bottom, lid
    assert [c.valence for c in poles] == [4, 4]
    assert all(c.closed for c in poles)
    # the collapsed edges: the lid's top row and the bottom's, four patches each
    assert len(net.poles) == 8
    assert {surfaces[s].name for s, _ in net.poles} == {f"teapot.{k}" for k in
                                                        (20, 21, 22, 23, 28, 29, 30, 31)}
    valences = sorted(c.valence for c in net.corners)
    # 22 corners inside (valence 4, the two poles among them), 16 on the free edges (rim, lid
    # edge, the tubes' ends) where two patches meet
    assert valences == [2] * 16 + [4] * 22
    assert all(c.regular and c.ordered for c in net.corners)
    assert all(c.closed == (c.valence == 4) for c in net.corners)
    assert len(net.free_edges) == 16


def test_the_teapot_s_components_reproduce_every_boundary():
    surfaces, net = teapot()
    found = sorted((c.size, c.shape, c.periodic) for c in net.components)
    # handle and spout: 2x2 tubes; lid: 4 round x 2 rows to its pole; body with the bottom:
    # 4 round x 4 rows (rim, body, bottom's pole)
    assert found == [(4, (2, 2), (True, False)), (4, (2, 2), (True, False)),
                     (8, (4, 2), (True, False)), (16, (4, 4), (True, False))]
    names = {c.size: sorted(int(surfaces[s].name.split(".")[1]) for s in c.placements)
             for c in net.components if c.size != 4}
    assert names == {8: list(range(20, 28)), 16: [*range(12), *range(28, 32)]}
    inside = []
    for component in net.components:
        assert component.conflicts == []
        assert grid_neighbours(component) == boundary_keys(net, component.boundaries)
        assert component.width_mismatch < 1e-12
        inside += component.boundaries
    assert sorted(inside) == list(range(len(net.boundaries)))


def test_the_teapot_s_summary():
    surfaces, net = teapot()
    summary = net.summary([s.name for s in surfaces])
    assert summary["boundaries"] == summary["g1"] == 52
    assert summary["crease"] == 0
    assert summary["corners_by_valence"] == {"2": 16, "4": 22}
    assert summary["pole_corners"] == 2
    assert sorted(c["size"] for c in summary["components"]) == [4, 4, 8, 16]
    handle = next(c for c in summary["components"] if "teapot.12" in c["surfaces"])
    assert handle["surfaces"] == ["teapot.12", "teapot.13", "teapot.14", "teapot.15"]


# ---------------------------------------------------------------- grids cut from one surface

def rebuilds(patches, origin, u_cuts, v_cuts, component):
    """Whether the placement and widths put every patch where it was: each patch's points, at
    the grid parameters its placement gives, are an affine image (a signed permutation times
    scales) of the original surface's parameters."""
    cum = [np.concatenate([[0.0], np.cumsum(w)]) for w in component.widths]
    u_edges, v_edges = np.r_[0.0, u_cuts, 1.0], np.r_[0.0, v_cuts, 1.0]
    s = np.linspace(0.0, 1.0, 5)
    grid_uv, original_uv = [], []
    for index, (r, c, flip_u, flip_v, swap) in enumerate(origin):
        p = component.placements[index]
        local = np.stack(np.meshgrid(s, s, indexing="ij"), -1).reshape(-1, 2)
        coords = [None, None]
        for k in (0, 1):
            g = p.axes[k]
            t = 1.0 - local[:, k] if p.flips[k] else local[:, k]
            coords[g] = cum[g][p.cell[g]] + t * (cum[g][p.cell[g] + 1] - cum[g][p.cell[g]])
        grid_uv.append(np.stack(coords, 1))
        before = local[:, ::-1] if swap else local  # the piece's own (u, v) before the changes
        su = 1.0 - before[:, 0] if flip_u else before[:, 0]
        sv = 1.0 - before[:, 1] if flip_v else before[:, 1]
        original_uv.append(np.stack([u_edges[r] + su * (u_edges[r + 1] - u_edges[r]),
                                     v_edges[c] + sv * (v_edges[c + 1] - v_edges[c])], 1))
    grid_uv, original_uv = np.concatenate(grid_uv), np.concatenate(original_uv)
    design = np.c_[original_uv, np.ones(len(original_uv))]
    fit, *_ = np.linalg.lstsq(design, grid_uv, rcond=None)
    linear = fit[:2]
    signed_permutation = np.count_nonzero(np.abs(linear) > 1e-9 * np.abs(linear).max()) == 2
    return signed_permutation and np.abs(design @ fit - grid_uv).max() < 1e-9 * cum[0][-1]


def check_one_grid(patches, origin, u_cuts, v_cuts):
    net = nw.network(patches, ANGLE)
    rows, columns = len(u_cuts) + 1, len(v_cuts) + 1
    assert len(net.boundaries) == rows * (columns - 1) + columns * (rows - 1)
    assert all(b.c1_after_reparameterisation for b in net.boundaries)
    assert len(net.components) == 1
    component = net.components[0]
    assert component.size == rows * columns and component.conflicts == []
    assert sorted(component.shape) == sorted((rows, columns))
    assert component.periodic == (False, False)
    assert grid_neighbours(component) == boundary_keys(net, range(len(net.boundaries)))
    assert component.width_mismatch < 1e-9
    assert rebuilds(patches, origin, u_cuts, v_cuts, component)
    assert all(c.regular for c in net.corners)
    inside = [c for c in net.corners if c.closed]
    assert len(inside) == (rows - 1) * (columns - 1) and all(c.valence == 4 for c in inside)
    return net


def test_a_3x3_grid_cut_from_one_surface_is_one_3x3_component():
    patches, origin = cut_grid(height_net(np.random.default_rng(3)), [0.3, 0.55], [0.2, 0.7])
    net = check_one_grid(patches, origin, [0.3, 0.55], [0.2, 0.7])
    placements = net.components[0].placements
    assert all(p.axes == (0, 1) and p.flips == (False, False) for p in placements.values())
    assert {p.cell for p in placements.values()} == {(i, j) for i in range(3) for j in range(3)}
    # the joints' reparameterisation: widths in the cut's proportions
    widths = net.components[0].widths
    np.testing.assert_allclose(np.array(widths[0]) / widths[0][0], [1.0, 0.25 / 0.3, 0.45 / 0.3])
    np.testing.assert_allclose(np.array(widths[1]) / widths[1][0], [1.0, 2.5, 1.5])


def test_a_grid_with_a_reversed_and_a_swapped_patch_is_still_one_component():
    changes = {4: (True, False, False), 7: (False, False, True)}
    patches, origin = cut_grid(height_net(np.random.default_rng(4)), [0.3, 0.55], [0.2, 0.7],
                               changes)
    net = check_one_grid(patches, origin, [0.3, 0.55], [0.2, 0.7])
    placements = net.components[0].placements
    assert placements[4].flips == (True, False) and placements[4].axes == (0, 1)
    assert placements[7].axes == (1, 0) and placements[7].flips == (False, False)
    others = [p for s, p in placements.items() if s not in changes]
    assert all(p.axes == (0, 1) and p.flips == (False, False) for p in others)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.integers(1, 3))
def test_any_split_of_a_surface_into_a_grid_is_rebuilt_by_its_component(seed, rows, columns):
    rng = np.random.default_rng(seed)
    u_cuts = np.sort(rng.uniform(0.1, 0.9, rows - 1))
    v_cuts = np.sort(rng.uniform(0.1, 0.9, columns - 1))
    if len(u_cuts) > 1 and np.diff(u_cuts).min() < 0.05 or \
            len(v_cuts) > 1 and np.diff(v_cuts).min() < 0.05:
        u_cuts, v_cuts = np.linspace(0, 1, rows + 1)[1:-1], np.linspace(0, 1, columns + 1)[1:-1]
    changes = {i: tuple(bool(x) for x in rng.integers(0, 2, 3)) for i in range(rows * columns)}
    patches, origin = cut_grid(height_net(rng), list(u_cuts), list(v_cuts), changes)
    if rows * columns == 1:
        net = nw.network(patches, ANGLE)
        assert net.boundaries == [] and net.components == [] and len(net.free_edges) == 4
        return
    check_one_grid(patches, origin, list(u_cuts), list(v_cuts))


# ---------------------------------------------------------------- extraordinary, creases

def hexagon_of_three():
    """A flat hexagon cut into three quads meeting at its centre: G1 (one plane) but the
    cross derivatives across each cut are not collinear (gamma != 0)."""
    angles = np.radians(60.0 * np.arange(6))
    rim = np.stack([np.cos(angles), np.sin(angles), np.zeros(6)], -1)
    centre = np.zeros(3)
    return [patch([[centre, rim[(2 * k + 2) % 6]], [rim[2 * k], rim[2 * k + 1]]], f"q{k}")
            for k in range(3)]


def cube_corner():
    """Three faces of a cube at one of its corners: creases of 90 degrees."""
    o, x, y, z = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    return [patch([[o, y], [x, x + y]], "bottom"), patch([[o, z], [y, y + z]], "left"),
            patch([[o, x], [z, z + x]], "back")]


@pytest.mark.parametrize("make, g1", [(hexagon_of_three, True), (cube_corner, False)])
def test_three_patches_round_a_corner_make_an_extraordinary_corner(make, g1):
    net = nw.network(make(), ANGLE)
    assert len(net.boundaries) == 3
    assert all(b.g1 == g1 for b in net.boundaries)
    assert not any(b.c1_after_reparameterisation for b in net.boundaries)
    centre = next(c for c in net.corners if np.linalg.norm(c.point) < 1e-12)
    assert centre.valence == 3 and centre.closed and centre.ordered and not centre.regular
    assert sorted(s for s, _ in centre.sectors) == [0, 1, 2]
    summary = net.summary(["a", "b", "c"])
    assert summary["extraordinary_corners"] == 1 and summary["corners_by_valence"]["3"] == 1
    assert net.components == []
    if not g1:
        assert summary["crease"] == 3
        np.testing.assert_allclose([b.crease_deg for b in net.boundaries], 90.0, atol=1e-9)
    else:
        assert min(b.gamma for b in net.boundaries) > 0.1


@pytest.mark.parametrize("fold_deg", [0.0, 30.0])
def test_a_crease_is_listed_as_a_crease(fold_deg):
    """Two flat bicubic patches along x = 1, the second folded up by fold_deg."""
    s = np.linspace(0.0, 1.0, 4)
    y, t = np.meshgrid(s, s, indexing="ij")
    first = np.stack([t, y, 0 * t], -1)
    angle = np.radians(fold_deg)
    second = np.stack([1 + t * np.cos(angle), y, t * np.sin(angle)], -1)
    # nets indexed (u along y, v across): first's v = 1 edge is second's v = 0 edge
    net = nw.network([patch(first, "flat"), patch(second, "folded")], ANGLE)
    (join,) = net.boundaries
    assert join.g1 == (fold_deg == 0.0)
    assert join.crease_deg == pytest.approx(fold_deg, abs=1e-9)
    assert net.summary(["flat", "folded"])["crease"] == int(fold_deg > 0)
    assert len(net.components) == (1 if fold_deg == 0.0 else 0)


@pytest.mark.parametrize("angle", [0.0, -1.0, 90.0, float("nan")])
def test_a_bad_angle_tolerance_is_refused(angle):
    with pytest.raises(InputError, match="angle tolerance"):
        nw.network(hexagon_of_three(), angle)


# ---------------------------------------------------------------- closed surfaces

def test_a_clamped_torus_is_one_surface_closed_by_its_two_seams():
    """The torus's seams are common boundaries of the surface with itself: its four corners
    one closed regular point, its grid one cell periodic both ways."""
    from offset_inspector.core.models import primitives
    net = nw.network([primitives.torus(2.0, 0.5)], ANGLE)
    assert [(b.a, b.b) for b in net.boundaries] == [(0, 0), (0, 0)]
    assert all(b.c1_after_reparameterisation for b in net.boundaries)
    (corner,) = net.corners
    assert corner.valence == 4 and corner.closed and corner.ordered and corner.regular
    assert net.free_edges == [] and net.closures == []
    (component,) = net.components
    assert component.shape == (1, 1) and component.periodic == (True, True)
    assert grid_neighbours(component) == boundary_keys(net, component.boundaries)


def test_the_bottle_closes_smoothly_round_its_axis_with_a_pole_at_the_bottom():
    """The bottle's body and shoulder have periodic knots round the axis (no seam, no free
    edge there), the body a pole at the bottom; one component of two rows, a ring."""
    from offset_inspector.core.models import models
    net = nw.network(models.bottle(), ANGLE)
    (join,) = net.boundaries
    assert join.g1 and join.c1_after_reparameterisation
    assert sorted(net.closures) == [(0, 1), (1, 1)]
    assert net.poles == [(0, (0, 0))] and net.free_edges == [(1, (0, 1))]  # the neck's rim
    assert all(c.regular and c.ordered for c in net.corners)
    assert sorted((c.pole, c.closed, c.valence) for c in net.corners) == [
        (False, False, 1), (False, True, 2), (True, True, 1)]
    (component,) = net.components
    assert component.size == 2 and sorted(component.shape) == [1, 2]
    ring = component.placements[0].axes[1]
    assert component.periodic[ring] and not component.periodic[1 - ring]
