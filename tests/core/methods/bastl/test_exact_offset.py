"""Exact rational offsets of quadratic triangular patches (Bastl et al., Sections 2-4): the
paper's Examples 1 and 2, exactness of every trimmed offset point, coverage of the whole
one-sided offset, subdivision along parabolic lines."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from offset_inspector.core.methods.bastl import exact_offset as eo
from offset_inspector.core.methods.bastl.bernstein import (IDENTITY_TRIANGLE, _lattice,
                                                           bernstein_multiply, divide_by_w,
                                                           evaluate_bernstein, quadratic_form)
from offset_inspector.core.methods.bastl.power_form import (_compose_linear, _pmul, _restricted,
                                                            d_matrices, parabolic_lines,
                                                            parabolic_polynomial,
                                                            power_coefficients, reparameterisation)
from offset_inspector.core.methods.bastl.subdivision import (lines_in_triangle,
                                                             subdivide_along_parabolic_lines)
from offset_inspector.core.methods.bastl.normals import _normal_polynomial, _unit
from offset_inspector.core.methods.bastl.cover import (DIRECTIONS, PATTERN_REACH, Cover,
                                                       _angle_cover, _area, _away_from,
                                                       _cap_centre, _edge_samples,
                                                       _frame, _pattern_search,
                                                       _support_triangle, _support_triangles,
                                                       _support_values, _triples,
                                                       cover_coordinates,
                                                       minimal_enclosing_triangle,
                                                       sphere_numerators)
from offset_inspector.core.methods.bastl.cones import normal_cones
from offset_inspector.core.methods.bastl.convolution import _row_ends, convolution
from offset_inspector.core.methods.bastl.pieces import AREA_STEPS, base_parameters, cover_parameters
from offset_inspector.core.methods.bastl.subpatches import (SINGULAR_LATTICE, _aspect,
                                                            _balanced_angle, _contact,
                                                            _normal_derivatives, _pole_edge_regular,
                                                            _singular_point)
from offset_inspector.core.splines import triangular as tri
from offset_inspector.core.errors import InputError
from offset_inspector.core.splines.triangular import TriangularBezier, bernstein_values


def example1():
    """Bastl Example 1, control points (30) in docs/DESIGN.md's canonical order."""
    points = [[1, 0, 0], [1 / 2, 2 / 5, 1 / 5], [0, 1, 0], [9 / 10, 1 / 5, 7 / 10],
              [5 / 6, 1, -7 / 15], [1, 1, -1 / 5]]
    return TriangularBezier.canonical(2, points, name="example1")


def example2():
    """Bastl Example 2, a(u, v) = (u, u^2 + v, v^2) (tests/core/splines/test_triangular.py)."""
    points = [[1, 1, 0], [0.5, 0.5, 0], [0, 1, 1], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0]]
    return TriangularBezier.canonical(2, points, name="example2")


def crossing_patch():
    """Example 2's surface over a triangle that its parabolic line v = 0 crosses."""
    return example2().restrict(np.array([[1.0, -0.4], [0.0, 0.6], [0.0, -0.4]]),
                               name="crossing")


def lattice(steps):
    i, j = np.indices((steps + 1, steps + 1))
    keep = i + j <= steps
    return i[keep] / steps, j[keep] / steps


def size_of(patch):
    return np.linalg.norm(np.ptp(patch.points, axis=0))


def proportional(a, b, tol=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return min(np.linalg.norm(a - b), np.linalg.norm(a + b)) < tol


def assert_exact(patch, pieces, distance, steps=60):
    """Every trimmed offset point c is a(u, v) + d N(u, v) at its base parameters, which lie in
    the base triangle (no piece beyond the offset), on the side asked for: (c - a) . (a_u x a_v)
    has the sign of d, and |c - a| = |d| (1e-9 of the size). Every piece has points inside its
    trim (no piece without area)."""
    size = size_of(patch)
    s, t = lattice(steps)
    cs, ct = _lattice(AREA_STEPS)
    for piece in pieces:
        inside = piece.inside(s, t)
        si, ti = s[inside], t[inside]
        assert inside.any() or piece.inside(cs, ct, tolerance=0).any(), "a piece with no area"
        u, v = base_parameters(piece, si, ti)
        assert np.all(u >= -1e-9) and np.all(v >= -1e-9) and np.all(u + v <= 1 + 1e-9)
        normals, _ = patch.normals(u, v)
        feet = patch.evaluate(u, v)
        points = piece.evaluate(si, ti)
        np.testing.assert_allclose(points, feet + distance * normals, atol=1e-9 * size, rtol=0)
        np.testing.assert_allclose(np.linalg.norm(points - feet, axis=1), abs(distance),
                                   atol=1e-9 * size, rtol=0)
        assert np.all(np.sign(np.sum((points - feet) * normals, axis=1)) == np.sign(distance))
    assert sum(piece.inside(s, t).sum() for piece in pieces) > 0


def assert_oriented(patch, pieces, steps=30):
    """Each piece's own normal c_s x c_t points the base's way (small distances: no folds)."""
    s, t = lattice(steps)
    for piece in pieces:
        inside = piece.inside(s, t) & (s > 0.01) & (t > 0.01) & (s + t < 0.99)
        u, v = base_parameters(piece, s[inside], t[inside])
        own, _ = piece.normals(s[inside], t[inside])
        base, _ = patch.normals(u, v)
        np.testing.assert_allclose(np.sum(own * base, axis=1), 1.0, atol=1e-6, rtol=0)


def assert_covers(patch, pieces, distance, steps=50, leave_out=()):
    """Every exact offset point a + d N of a dense sample of the base triangle is a point of
    some piece inside its trim (no missing part). A parabolic edge maps to the single pole
    of an angle cover (its offset is the limit of its neighbours'): its samples are moved
    1e-4 inwards. leave_out: (u, v) points not sampled (a singular corner, blown up into an
    arc of limit normals: its sample is one limit, where two base-point trims vanish)."""
    size = size_of(patch)
    u, v = lattice(steps)
    keep = np.ones(len(u), bool)
    for point in leave_out:
        keep &= np.hypot(u - point[0], v - point[1]) > 1e-12
    u, v = u[keep], v[keep]
    normals, _ = patch.normals(u, v)
    poles = [np.array(p.meta["cover"]["pole"]) for p in pieces
             if p.meta["cover"]["kind"] == "angle"]
    at_pole = np.zeros(len(u), bool)
    for pole in poles:
        at_pole |= normals @ pole > 1 - 1e-12
    u[at_pole] += 1e-4 * (1 / 3 - u[at_pole])
    v[at_pole] += 1e-4 * (1 / 3 - v[at_pole])
    normals, _ = patch.normals(u, v)
    exact = patch.evaluate(u, v) + distance * normals
    found = np.zeros(len(u), bool)
    for piece in pieces:
        s, t = cover_parameters(piece, normals)
        mine = (s >= -1e-12) & (t >= -1e-12) & (s + t <= 1 + 1e-12) & ~found
        if not mine.any():
            continue
        s, t = s[mine], t[mine]
        for attempt in range(2):   # the cover's preimage, then (where it fails) refined
            hit = piece.inside(s, t, tolerance=1e-9)
            close = np.linalg.norm(piece.evaluate(s, t) - exact[mine], axis=1)
            found[np.flatnonzero(mine)[hit & (close < 1e-7 * size)]] = True
            if attempt == 0:
                s, t = on_base_map(piece, s, t, u[mine], v[mine])
    assert found.all(), f"{(~found).sum()} of {len(u)} offset points not covered"


def on_base_map(piece, s, t, u, v, steps=8, h=1e-7):
    """(s, t) refined by Newton (finite differences) until the piece's base map (36) gives
    (u, v): the normal's preimage in the cover (cover_parameters) loses digits near an angle
    cover's pole, where the normals of Blender's float32 torus along a parabolic edge differ
    from the pole by 1e-9 (its sample 1e-4 off the edge then misplaced by 3e-5); the piece
    point there is still the exact offset to 5e-11."""
    for _ in range(steps):
        ub, vb = base_parameters(piece, s, t)
        us, vs = base_parameters(piece, s + h, t)
        ut, vt = base_parameters(piece, s, t + h)
        jac = np.stack([np.stack([us - ub, ut - ub], -1), np.stack([vs - vb, vt - vb], -1)],
                       1) / h
        ok = np.abs(np.linalg.det(jac)) > 1e-300
        step = np.zeros((len(s), 2))
        step[ok] = np.linalg.solve(jac[ok], np.stack([u - ub, v - vb], -1)[ok][..., None])[..., 0]
        s, t = s + step[:, 0], t + step[:, 1]
    return s, t


# ------------------------------------------------------------------ Example 1

def test_example1_parabolic_polynomial_is_31_with_three_lines_outside():
    a = power_coefficients(example1())
    poly = parabolic_polynomial(a)
    expected = np.zeros((4, 4))
    expected[3, 0], expected[2, 1], expected[2, 0] = 64, 166, 9
    expected[1, 2], expected[1, 1], expected[1, 0] = 112, -164, -946
    expected[0, 3], expected[0, 2], expected[0, 1], expected[0, 0] = 20, -186, -1562, -1081
    assert proportional(poly.ravel(), expected.ravel(), 1e-12)
    lines = parabolic_lines(poly)
    assert len(lines) == 3
    # the product of the three lines is the polynomial (31)
    u, v = np.random.default_rng(1).normal(size=(2, 50))
    product = np.prod([line[0] * u + line[1] * v + line[2] for line in lines], axis=0)
    value = sum(expected[i, j] * u ** i * v ** j for i in range(4) for j in range(4))
    assert proportional(product, value, 1e-9)
    # none meets the domain triangle
    corners = IDENTITY_TRIANGLE
    for line in lines:
        values = corners @ line[:2] + line[2]
        assert np.all(values > 1e-3) or np.all(values < -1e-3)
    assert len(subdivide_along_parabolic_lines(lines)) == 1


def test_example1_cones_are_f1_f2_f3_and_offset_degree_10():
    a = power_coefficients(example1())
    cones = normal_cones(a)
    # monomials x^2, y^2, z^2, xy, xz, yz
    paper = [[25, 0, 538, 510, -697, -480], [17, -48, -191, 80, -120, 158],
             [65, -36, -2, 2, -219, 158]]
    for cone, f in zip(cones, paper):
        assert cone[0] == "quadric" and proportional(cone[1], f, 1e-8)
    pieces = eo.offset_patch(example1(), 0.25)
    assert all(p.degree == 10 and p.meta["gauss_image"] == "triangle" for p in pieces)
    assert all(len(p.trim) == 3 and [g.degree for g in p.trim] == [4, 4, 4] for p in pieces)
    assert pieces[0].meta["role"] == "offset" and pieces[0].meta["distance"] == 0.25


@pytest.mark.parametrize("example, distance", [(example1, 0.25), (example1, -0.4),
                                               (example2, 0.3), (example2, -0.2)],
                         ids=["example1-out", "example1-in", "example2-out", "example2-in"])
def test_examples_offsets_are_exact_and_complete(example, distance):
    patch = example()
    pieces = eo.offset_patch(patch, distance)
    assert_exact(patch, pieces, distance)
    assert_covers(patch, pieces, distance)


@pytest.mark.parametrize("patch", [example1(), example2(), crossing_patch()],
                         ids=["example1", "example2", "crossing"])
def test_offset_pieces_keep_the_base_orientation(patch):
    assert_oriented(patch, eo.offset_patch(patch, 0.01))


# ------------------------------------------------------------------ Example 2

def test_example2_biangle_degree_8_and_cones():
    patch = example2()
    pieces = eo.offset_patch(patch, 0.3)
    assert all(p.meta["gauss_image"] == "biangle" and p.degree == 8 for p in pieces)
    cones = normal_cones(power_coefficients(patch))
    assert cones[0][0] == "plane" and proportional(cones[0][1], [1, 0, 0])      # f1 = x
    assert cones[1] is None                                  # the parabolic edge v = 0
    assert cones[2][0] == "quadric" and proportional(cones[2][1], [0, 1, 0, 0, 1, 2])
    # g_1 = f_1(b) (quadratic) and g_2 = f_2(b) (quartic) vanish on s + t = 1 (the pole):
    # the trim keeps g_i / (1 - s - t), linear and cubic
    assert [g.degree for g in pieces[0].trim] == [1, 3]


def test_example2_common_factor_cancels_exactly():
    """The reparameterisation's numerators and denominator all vanish on s + t = 1."""
    patch = example2()
    a = power_coefficients(patch)
    normal = _normal_polynomial(a)
    lines = parabolic_lines(parabolic_polynomial(a))
    cover = _angle_cover(normal, a, _contact(a, lines), d_matrices(a)[0])
    bn, _ = sphere_numerators(cover)
    for matrix in d_matrices(a):
        _, residue = divide_by_w(quadratic_form(bn, 2, matrix), 4)
        assert residue < 1e-13


# ------------------------------------------------------------------ subdivision, others

def test_crossing_parabolic_line_subdivides_and_stays_exact():
    patch = crossing_patch()
    lines = parabolic_lines(parabolic_polynomial(power_coefficients(patch)))
    assert len(lines) == 1 and len(subdivide_along_parabolic_lines(lines)) >= 2
    pieces = eo.offset_patch(patch, 0.2)
    assert len({p.meta["subpatch"] for p in pieces}) >= 2
    assert_exact(patch, pieces, 0.2)
    assert_covers(patch, pieces, 0.2)


def test_random_patch_offset_is_exact_and_complete():
    rng = np.random.default_rng(7)
    points = np.array([[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0], [0, 0.5, 0],
                       [0, 0, 0]], float)
    points[:, 2] += rng.normal(scale=0.3, size=6)
    patch = TriangularBezier.canonical(2, points, name="random")
    pieces = eo.offset_patch(patch, 0.15)
    assert_exact(patch, pieces, 0.15)
    assert_covers(patch, pieces, 0.15)


@settings(max_examples=4)
@given(st.integers(0, 10 ** 6), st.floats(-0.4, 0.4).filter(lambda d: abs(d) > 0.01))
def test_random_graph_patches_offset_exactly_and_completely(seed, distance):
    """Random non-developable graph-like patches (no singular points), with whatever
    parabolic lines they have: exact, complete, no piece beyond."""
    rng = np.random.default_rng(seed)
    points = np.array([[1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [0.5, 0, 0], [0, 0.5, 0],
                       [0, 0, 0]], float)
    points[:, 2] += rng.normal(scale=0.35, size=6)
    points[:, :2] += rng.normal(scale=0.1, size=(6, 2))
    patch = TriangularBezier.canonical(2, points, name="random")
    pieces = eo.offset_patch(patch, distance)
    assert all(p.degree in (8, 10) and not p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers(patch, pieces, distance, steps=40)


def power_patch(terms, triangle, name):
    """The quadratic patch with power-form coefficients {(a, b): vector} over `triangle`."""
    power = np.zeros((3, 3, 3))
    for (i, j), vector in terms.items():
        power[i, j] = vector
    whole = TriangularBezier.canonical(2, tri.power_to_bernstein(power), name=name)
    return TriangularBezier.canonical(2, whole.restrict(np.array(triangle)).points, name=name)


def test_gauss_image_beyond_a_hemisphere_is_split_and_stays_exact():
    """A paraboloid (u, v, u^2 + v^2) over a big triangle: the normals spread over almost a
    hemisphere, the patch is split until each part's image fits a cover."""
    patch = power_patch({(1, 0): [1, 0, 0], (0, 1): [0, 1, 0], (2, 0): [0, 0, 1],
                         (0, 2): [0, 0, 1]}, [[4, -2], [-2, 4], [-2, -2]], "paraboloid")
    pieces = eo.offset_patch(patch, 0.5)
    assert len({p.meta["subpatch_triangle"][0][0] for p in pieces}) > 1
    assert_exact(patch, pieces, 0.5, steps=40)
    assert_covers(patch, pieces, 0.5, steps=40)


def test_singular_point_in_the_domain_is_refused():
    """The Steiner patch (u + v, u^2, v^2) (Table 1, type iii) is singular at its origin."""
    patch = power_patch({(1, 0): [1, 0, 0], (0, 1): [1, 0, 0], (2, 0): [0, 1, 0],
                         (0, 2): [0, 0, 1]}, [[1, -0.3], [-0.3, 1], [-0.3, -0.3]], "steiner")
    with pytest.raises(InputError, match="steiner: singular point"):
        eo.offset_patch(patch, 0.2)


def test_planar_patch_is_translated():
    flat = TriangularBezier.canonical(2, [[1, 0, 0], [0.6, 0.5, 0], [0, 1, 0], [0.4, 0, 0],
                                          [0, 0.5, 0], [0, 0, 0]], name="flat")
    (moved,) = eo.offset_patch(flat, 0.5)
    np.testing.assert_allclose(moved.points, flat.points + [0, 0, 0.5], atol=1e-15, rtol=0)


def cylinder_covered(patch, pieces, distance, steps=40):
    """Every a + d N of the patch is a point of some piece inside its trim (the inverse map
    of the parabolic cylinder's construction, eo.cylinder_parameters)."""
    u, v = lattice(steps)
    normals, _ = patch.normals(u, v)
    exact = patch.evaluate(u, v) + distance * normals
    found = np.zeros(len(u), bool)
    for piece in pieces:
        s, t = eo.cylinder_parameters(piece, patch, u, v)
        close = np.linalg.norm(piece.evaluate(s, t) - exact, axis=1) < 1e-9 * size_of(patch)
        found |= piece.inside(s, t, tolerance=1e-9) & close
    assert found.all(), f"{(~found).sum()} of {len(u)} offset points not covered"


@pytest.mark.parametrize("distance", [0.3, -0.3])
@pytest.mark.parametrize("terms, triangle", [
    ({(1, 0): [1, 0, 0], (0, 1): [0, 1, 0], (2, 0): [0, 0, 1]}, [[1, 0], [0, 1], [0, 0]]),
    ({(1, 0): [1, 0.2, 0.1], (0, 1): [0.1, 1, -0.3], (2, 0): [0, 0.6, 0.8],
      (1, 1): [0, 1.2, 1.6], (0, 2): [0, 0.6, 0.8]}, [[0.9, -0.2], [-0.3, 0.8], [-0.4, -0.5]])],
    ids=["u2", "skew"])
def test_parabolic_cylinder_offsets_exactly(terms, triangle, distance):
    """A parabolic cylinder (developable: the parabolic polynomial (8) vanishes, D = 0,
    Remark 7): (u, v, u^2), and a skew one (0.6, 0.8) (u + v)^2 over a triangle with the
    profile's vertex inside, is offset through its profile parabola's rational unit normal
    (Euler's substitution for |m| = sqrt(A sigma^2 + 2 B sigma + C)): degree 6, exact, on the
    side asked, covering, oriented like the base (at d = 0.01: beyond d kappa = 1 the offset
    folds)."""
    patch = power_patch(terms, triangle, "cylinder")
    a = power_coefficients(patch)
    assert not np.any(parabolic_polynomial(a))
    pieces = eo.offset_patch(patch, distance)
    assert all(p.degree == 6 and p.meta["gauss_image"] == "arc" and not p.meta.get("flags")
               for p in pieces)
    assert_exact(patch, pieces, distance)
    cylinder_covered(patch, pieces, distance)
    s, t = lattice(20)
    for piece in eo.offset_patch(patch, 0.01 * np.sign(distance)):   # small: no cusp
        inside = piece.inside(s, t) & (s > 0.01) & (t > 0.01) & (s + t < 0.99)
        u, v = base_parameters(piece, s[inside], t[inside])
        own, _ = piece.normals(s[inside], t[inside])
        base, _ = patch.normals(u, v)
        assert np.all(np.sum(own * base, axis=1) > 0)


def test_quadratic_cone_is_refused():
    """(u^2, uv, v^2) is a quadratic cone (developable, not a cylinder: Remark 7's D^u = D^v
    = 0), refused with a message saying so."""
    cone = power_patch({(2, 0): [1, 0, 0], (1, 1): [0, 1, 0], (0, 2): [0, 0, 1]},
                       [[1.0, 0.2], [0.2, 1.0], [1.0, 1.0]], "cone")
    assert not np.any(parabolic_polynomial(power_coefficients(cone)))
    with pytest.raises(InputError, match="cone: the patch is developable .* not a parabolic"):
        eo.offset_patch(cone, 0.3)


def test_reparameterisation_23_inverts_the_normal_map():
    """Eq. (23): the point of Example 1 with normal n(u, v) is (u, v) again."""
    a = power_coefficients(example1())
    u, v = lattice(9)
    normals = _normal_polynomial(a)(u, v)
    ub, vb = reparameterisation(a, normals)
    np.testing.assert_allclose(np.c_[ub, vb], np.c_[u, v], atol=1e-12, rtol=0)


def test_bernstein_product_matches_values():
    rng = np.random.default_rng(2)
    p, q = rng.normal(size=10), rng.normal(size=(6, 3))
    s, t = lattice(7)
    product = bernstein_multiply(p, 3, q, 2)
    np.testing.assert_allclose(bernstein_values(5, s, t) @ product,
                               (bernstein_values(3, s, t) @ p)[:, None]
                               * (bernstein_values(2, s, t) @ q), atol=1e-12, rtol=0)


def test_offset_entry_point_exact_method():
    from offset_inspector.core.offset import offset
    results = offset([example1(), example2()], "exact", 0.2)
    assert {p.meta["source_patch"] for p in results} == {0, 1}
    assert all(p.meta["method"] == "exact" and p.meta["role"] == "offset" for p in results)
    assert {p.meta["degree"] for p in results} == {8, 10}
    # the pieces ARE the exact offsets of the patches given: their error is 0, not sampled
    for piece in results:
        assert (piece.meta["max_error"], piece.meta["max_error_to_offset"],
                piece.meta["max_error_from_offset"]) == (0.0, 0.0, 0.0)
        assert piece.meta["error_measure"] == "exact" and "spline_distance" not in piece.meta
    with pytest.raises(InputError, match="quadratic"):
        offset([example1().elevate()], "exact", 0.2)
    with pytest.raises(InputError, match="fit"):
        offset([example1()], "exact", 0.2, fit="polygon")


def test_a_general_surface_s_offsets_measure_their_distance_from_its_offset():
    """Example 3's surface through a 1 x 1 spline (4 triangles) at d = 0.3: each piece reports
    its distance from the surface's own exact offset, both ways (> 0: the spline is not the
    surface), its triangle's distance from the surface as spline_distance, and a flag when a
    tolerance is missed (test_exact_pipeline compares the figures with an independent
    measurement)."""
    from offset_inspector.core import offset
    from offset_inspector.core.methods.bastl import quadratic_spline as qs
    surface = qs.example3_surface(spans=6)
    results = offset.offset([surface], "exact", 0.3, 0.5, grid=(1, 1))
    triangles, pieces = results[:4], results[4:]
    assert len(pieces) >= 4
    for piece in pieces:
        meta = piece.meta
        assert meta["error_measure"] == "sampled"
        assert meta["max_error"] == max(meta["max_error_to_offset"], meta["max_error_from_offset"])
        assert meta["max_error"] > 0
        assert meta["spline_distance"] == triangles[meta["source_patch"]].meta["spline_distance"]
        assert ("flags" in meta) == (meta["max_error"] > 0.5)


# ------------------------------------------------------------------ Blender's primitives

# Quadratic triangles of the C1 quadratic splines (quadratic_spline.approximate, default grid)
# of Blender's NURBS primitives as Blender 5.0 builds them (tests/blender/test_exact_primitives
# checks that the engine makes these very triangles from Blender's own splines).
SPHERE_28 = [[1.675094193512968, 4.139169423877931e-09, -0.9856919406584351],
             [2.280759792498839, 7.436665450111235e-09, 0.0],
             [1.675094193512968, 4.1391694516335065e-09, 0.9856919406584351],
             [1.977926993254738, 0.8311318406503614, -0.49284597174396516],
             [1.977926993254738, 0.8311318406503614, 0.49284597174396527],
             [1.4120501716734482, 1.407697615253063, 5.551115123125783e-17]]
SPHERE_3 = [[-0.009380248097684465, -0.01238663308635235, -2.0175564873990934],
            [-0.034367747136729104, -0.01721505515199509, -2.0200006046543715],
            [0.038752257810262855, -0.04481348045363605, -2.006945420841221],
            [-0.007822247793357717, -0.554842797330457, -1.9936557951709397],
            [-0.5796894938427701, 0.033219028362780345, -1.9973300459798662],
            [-0.6949435523450946, -0.6906256287138358, -1.735897531376452]]
# triangle 11: Algorithm 1 cuts a strip of width 0.005-0.012 between a parabolic line and the
# edge u + v = 1; its Gauss image is tiny and next to the pole of its angle cover
TORUS_11 = [[0.012414282094129592, -0.7306301178337562, 0.2407607495361958],
            [-0.6898562546154527, -0.7510234560889189, 0.24329320245455305],
            [-0.7611286197387951, 0.0563747671522771, 0.2363854540755729],
            [-0.3384408310173933, -0.6202930732488243, 0.24202697599537437],
            [-0.6041028709422087, -0.3485936220040687, 0.23983932826506296],
            [-0.41562189185697107, -0.42545579338123407, 0.18044320845136755]]
TORUS_5 = [[-0.7611286197387951, 0.0563747671522771, 0.2363854540755729],
           [-0.6898562546154527, -0.7510234560889189, 0.24329320245455305],
           [0.012414282094129592, -0.7306301178337562, 0.2407607495361958],
           [-0.8468820034120391, -0.34605506693257304, 0.239839328265063],
           [-0.3390011415039299, -0.8613605006738505, 0.24202697599537443],
           [-0.6565972153579513, -0.6669386991820148, 0.18044320845136758]]
TORUS_10 = [[0.00685410071371001, -0.4926432230338149, 0.0027357631380819578],
            [0.012974592580666189, -0.48956269040872996, 0.24076074953619575],
            [0.012414282094129592, -0.7306301178337562, 0.2407607495361958],
            [-0.22714091277173332, -0.5023179647583994, 0.12104708863767219],
            [-0.3384408310173933, -0.6202930732488243, 0.24202697599537437],
            [-0.41562189185697107, -0.42545579338123407, 0.18044320845136755]]
TORUS_22 = [[0.7146848236713252, 4.956581811654814e-10, 0.2382282971638272],
            [0.9560221819944702, 1.3061067505315549e-09, 0.23822829716382724],
            [0.9635997193554708, 1.8567181507556096e-09, 0.004138098304781446],
            [0.8353535003990911, -0.35511838913624333, 0.23822829689083286],
            [0.9598109509161412, -0.4761740296416405, 0.12118319785042127],
            [0.6615401730608969, -0.6585705960301642, 0.1803388604637192]]


# Blender's torus at the default tolerance's grid (16 x 20, d = 0.1), triangle 158 (cell
# [7, 2]): a parabolic line passes 0.0014 from its corner (1, 0)
TORUS_158 = [[-0.43578592768639135, -0.6103179696574041, 0.25025659477882206],
             [-0.46189586438968194, -0.6468676330281125, 0.25025659477882206],
             [-0.48927361619867604, -0.6852265970820932, 0.23227291562439079],
             [-0.49985640487810235, -0.5922928514853807, 0.2502425740162306],
             [-0.5328527961234544, -0.6252837503997943, 0.2412745021922452],
             [-0.5625761253522519, -0.5625347790728105, 0.24576287784126033]]


@pytest.mark.parametrize("distance", [0.1, -0.1])
def test_blender_torus_corner_cut_by_a_parabolic_line_keeps_its_digits(distance):
    """Blender's torus at 16 x 20, triangle 158: Algorithm 1 cuts off its corner (1, 0) by a
    parabolic line 0.0014 away (a sub-triangle of 2e-6 of the area). Its power form taken from
    its own restricted control points (Eq. 4: second differences of points 1e-4 apart) had
    lost 8 digits: the base map (36) was 6e-10 off, no cover passed its checks, the corner
    was split 4 times (88 pieces, 16 parts left out, 242 s). Composed from the patch's power
    form (compose_power_form): 3 pieces, exact, covering, the corner included."""
    patch = TriangularBezier.canonical(2, TORUS_158, name="torus.158")
    a = power_coefficients(patch)
    lines = parabolic_lines(parabolic_polynomial(a))
    corner = [t for t in subdivide_along_parabolic_lines(lines) if _area(t) < 1e-5]
    assert len(corner) == 1
    sub = _restricted(patch, corner[0])
    b = power_coefficients(sub)
    own = power_coefficients(TriangularBezier.canonical(2, sub.points))
    # the composed second-order terms are the patch's (a20' = a20 p^2 + a11 p r + a02 r^2 ...)
    # to rounding; those from the sub-triangle's own points are off in their 8th digit
    p, r = corner[0][0] - corner[0][2]
    exact20 = a["20"] * p * p + a["11"] * p * r + a["02"] * r * r
    np.testing.assert_allclose(b["20"], exact20, rtol=1e-14, atol=0)
    assert np.linalg.norm(own["20"] - exact20) > 1e-10 * np.linalg.norm(exact20)
    pieces = eo.offset_patch(patch, distance)
    assert len(pieces) <= 4 and not any(p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, distance, steps=60)
    assert_covers(patch, pieces, distance, steps=60)


# more of Blender's torus at 16 x 20 (d = 0.1): triangles next to its parabolic circles
TORUS_16x20 = {
    541: [[0.6103180714294253, -0.43575684000918313, 0.2502638082291473],
          [0.6829183692631056, -0.33379560057304225, 0.25026080727024563],
          [0.7166634368977504, -0.22043485405821137, 0.25026222206646864],
          [0.6648947763303764, -0.39782457772517954, 0.25026230774969643],
          [0.7212490322080205, -0.2837167742993395, 0.2502615146683571],
          [0.7140300838189023, -0.35101869154696314, 0.2457644426710207]],
    611: [[0.7504085044809494, -1.8975626625561404e-11, 0.2502636368621137],
          [0.7504085045323952, -0.10707410754338047, 0.2502636368626916],
          [0.7166634368977504, -0.22043485405821137, 0.25026222206646864],
          [0.7279365431914493, -0.05353705378084546, 0.2502636368624026],
          [0.7120778415874801, -0.15715293381708326, 0.25026292946458006],
          [0.6969798364544694, -0.10205442339167561, 0.24576448757439084]],
    674: [[0.6287025422228694, 0.19337811228824467, 0.23226969382796814],
          [0.6737471802768998, 0.2072317588198776, 0.25026222206476106],
          [0.7166634386424866, 0.22043485281595335, 0.25026222206476106],
          [0.6660231304514505, 0.1505717923538075, 0.2412653382863703],
          [0.7120778423532017, 0.1571529331626534, 0.25026292946314843],
          [0.696979836795727, 0.10205442304868344, 0.24576448757409752]],
    738: [[0.5354050567338412, 0.38227309513035745, 0.23226834130958976],
          [0.5737649650895127, 0.40966012169577354, 0.25026380822064603],
          [0.6103180774272533, 0.4357568368772229, 0.25026380822064603],
          [0.5864354844546251, 0.35125226019226274, 0.24126737068430137],
          [0.6283416689724912, 0.37172785991112545, 0.2502623077443162],
          [0.632384130510405, 0.31088296933272014, 0.24576444267533754]],
    931: [[-5.242305521152568e-06, 0.7504087165846459, 0.2502605555912064],
          [0.10707940585406683, 0.7504087165396438, 0.2502722091830073],
          [0.22043694200975486, 0.7166632939338453, 0.2502645314240851],
          [0.053540768632187985, 0.7279381627549967, 0.2502663823871068],
          [0.1571538440314601, 0.7120763910882587, 0.2502683703035462],
          [0.10205757241619615, 0.6969797779613698, 0.24576473387879147]],
    1056: [[-0.22042239807409203, 0.7166632902372081, 0.2502667691370097],
          [-0.20722915733273373, 0.6737440621654263, 0.2502667691370097],
          [-0.19336703903186073, 0.6287029428728281, 0.2322666013936095],
          [-0.27049203150790424, 0.6783309630050972, 0.2502757027058118],
          [-0.2500165860581247, 0.636425613573065, 0.24126009550766445],
          [-0.3108660167852301, 0.6323843469832673, 0.2457653555106363]],
}


@pytest.mark.parametrize("number", sorted(TORUS_16x20))
def test_blender_torus_at_the_tolerance_grid_offsets_in_few_exact_covering_pieces(number):
    """Triangles of Blender's torus at 16 x 20 that were bloated, flagged or left gaps (on
    main: 541 3 pieces, one offset point uncovered (26 with the composed power form alone,
    its unit-ray angle's positive pieces); 611 32 pieces, 16 parts left out (a strip 1e-4 wide
    whose map (36) rounds at 2e-6 of its width, _cover_checks); 674 a spike of D_c cut off
    at its corner (_trimmed_pieces' outline); 738 a corner sliver left out (cones of a tiny
    triangle, SLIVER_AREA); 931 its edge u + v = 1 uncovered (a strip's cone 3e-9 below 0
    on its edge, xi rounded near the pole); 1056 a corner's normal outside its angle (the
    vertex margin over the opening's sine)): at most 3 pieces each, none flagged, exact and
    covering at d = +-0.1."""
    patch = TriangularBezier.canonical(2, TORUS_16x20[number], name=f"torus.{number}")
    for distance in (0.1, -0.1):
        pieces = eo.offset_patch(patch, distance)
        assert len(pieces) <= 3 and not any(p.meta.get("flags") for p in pieces)
        assert_exact(patch, pieces, distance, steps=40)
        assert_covers(patch, pieces, distance, steps=60)


# Blender's torus as Blender stores it (float32 control points), 4 x 4 grid, triangle 55 (on
# the outer equator): its parabolic polynomial is 1 + u + v + 1e-8 (v^2 - u^2) to 1e-8
TORUS_55 = [[-0.9671274353873838, -1.1821923773247534e-08, 8.592346629773673e-17],
            [-0.9671274197514496, 0.9671273519998772, -1.1102230246251565e-16],
            [-1.9892373255725262e-08, 0.9671273632905923, -4.163336342344337e-17],
            [-0.9671274275694165, 0.4835636700889767, 0.12087947092036916],
            [-0.4835637198219113, 0.9671273576452348, 0.12087947129928145],
            [-0.6648829176125441, 0.664882858574915, 0.18131920670852736]]


def polynomial_values(poly, u, v):
    return np.polynomial.polynomial.polyval2d(u, v, poly)


def test_a_parabolic_polynomial_with_tiny_top_terms_gives_its_true_line():
    """Blender's float32 torus, triangle 55: the top-degree terms of P (1e-8) decided the
    lines' directions, off by their rounding, and the line read was u + v = 0.55 across the
    domain (P = 1.5 there): Algorithm 1 cut the elliptic patch along it and 32 parts of its
    sub-triangles were left out (61 flagged pieces, 7 s). Now the one line is the one near
    which P vanishes, outside the domain (u + v = -1), P keeps its sign on the domain and the
    patch is offset in one exact, covering piece."""
    patch = TriangularBezier.canonical(2, TORUS_55, name="torus.55")
    poly = parabolic_polynomial(power_coefficients(patch))
    s, t = lattice(20)
    assert np.all(polynomial_values(poly, s, t) > 0.5)         # elliptic all over
    lines = parabolic_lines(poly)
    assert len(lines) == 1
    np.testing.assert_allclose(lines[0], np.array([1, 1, 1]) / np.sqrt(2), atol=1e-7)
    assert subdivide_along_parabolic_lines(lines)[0].tolist() == IDENTITY_TRIANGLE.tolist()
    for distance in (0.1, -0.1):
        pieces = eo.offset_patch(patch, distance)
        assert len(pieces) == 1 and not pieces[0].meta.get("flags")
        assert_exact(patch, pieces, distance, steps=40)
        assert_covers(patch, pieces, distance, steps=40)


@settings(max_examples=20)
@given(st.sampled_from(["elliptic", "hyperbolic", "crossing"]), st.integers(0, 10 ** 6))
def test_parabolic_lines_of_rounded_patches_are_lines_where_p_vanishes(kind, seed):
    """A random quadratic triangle's control points rounded to float32 (as Blender stores
    them): every line parabolic_lines gives is one on which P vanishes near the domain (1e-6
    of its size there), and a crossing patch's parabolic line is still found, within 1e-6 of
    the unrounded patch's (the reading from the top-degree terms found only lines 1e5 away:
    the patch was split and parts left out)."""
    patch = random_quadratic(np.random.default_rng(seed), kind)
    rounded = TriangularBezier.canonical(2, patch.points.astype(np.float32).astype(float))
    poly = parabolic_polynomial(power_coefficients(rounded))
    s, t = lattice(8)
    size = np.max(np.abs(polynomial_values(poly, s, t)))
    lines = parabolic_lines(poly)
    for line in lines:
        foot = np.array([1, 1]) / 3 - (line[:2] @ [1 / 3, 1 / 3] + line[2]) * line[:2]
        along = foot + np.linspace(-1, 1, 9)[:, None] * [-line[1], line[0]]
        assert np.max(np.abs(polynomial_values(poly, along[:, 0], along[:, 1]))) < 1e-6 * size
    if kind == "crossing":
        (true,) = parabolic_lines(parabolic_polynomial(power_coefficients(patch)))
        assert any(min(np.abs(line - true).max(), np.abs(line + true).max()) < 1e-6
                   for line in lines)


@pytest.mark.parametrize("distance", [0.5, -0.5])
def test_blender_sphere_triangle_offset_stays_over_its_triangle(distance):
    """Triangle 28 of Blender's sphere (radius 2, 3 x 4 spline): the normals along its edge
    u + v = 1 lie nearly in a plane, the paper's cone (38) is nearly a plane pair, and f_3 >= 0
    held just beyond the edge: its one piece reached base points with u + v = 1.026 (41 of a
    41-step lattice's points). The base-point trims keep it over the triangle."""
    patch = TriangularBezier.canonical(2, SPHERE_28, name="sphere.28")
    pieces = eo.offset_patch(patch, distance)
    assert len(pieces) == 1
    assert_exact(patch, pieces, distance)
    assert_covers(patch, pieces, distance)


def test_blender_sphere_pole_triangle_is_exact_on_its_own_side():
    """Triangle 3 of Blender's sphere touches the pole: its own normal a_u x a_v turns to point
    outwards on about 6 % of it (the spline does not collapse the pole), so its exact offset at
    d = +0.5 (inwards for the sphere) reaches radius 2.5 there, on the side a_u x a_v asks for.
    Every piece point is at exactly d along the triangle's own normal, all of it covered."""
    patch = TriangularBezier.canonical(2, SPHERE_3, name="sphere.3")
    pieces = eo.offset_patch(patch, 0.5)
    assert not any(p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, 0.5, steps=40)
    assert_covers(patch, pieces, 0.5, steps=30)


@pytest.mark.parametrize("points, most", [(TORUS_5, 1), (TORUS_22, 12), (TORUS_10, 8)],
                         ids=["torus5-line-near-edge", "torus22-line-near-corner",
                              "torus10-refused-before"])
def test_blender_torus_triangles_next_to_parabolic_lines(points, most):
    """Triangles of Blender's torus (4 x 4 spline) next to its parabolic circles (K = 0):
    triangle 5 has a parabolic line just outside an edge (58 pieces, 20 of them flagged with
    parts left out, before; now 1: offset as part of the patch over the triangle prolonged to
    the line, Case 2 of Algorithm 2); 22 and 10 are cut by a line near a corner (267 pieces in
    360 s, and refused, before: the sub-triangle with an edge on the line was taken for one
    without, as its parabolic lines were recomputed from its own tiny polynomial (8))."""
    patch = TriangularBezier.canonical(2, points, name="torus")
    for distance in (0.1, -0.1):
        pieces = eo.offset_patch(patch, distance)
        assert len(pieces) <= most and not any(p.meta.get("flags") for p in pieces)
        assert_exact(patch, pieces, distance, steps=40)
        assert_covers(patch, pieces, distance, steps=30)


@pytest.mark.parametrize("distance", [0.1, -0.1])
def test_blender_torus_strip_along_a_parabolic_line_is_offset_without_gaps(distance):
    """Blender's torus, triangle 11: on the strip between the parabolic line and the edge
    u + v = 1 the angle cover's Q (36) is 4e-8 of its value at the angle's vertex on the pole
    edge, yet keeps one sign there: regular relative to the edge (_pole_edge_regular). Before,
    the strip was split 4 times and 16 parts were left out (45 flagged pieces, 14 s). The
    cover is taken with its rays scaled to its vertex's distance (_balanced_angle): 9 pieces
    (44 with unit rays, whose denominators spanned 20 orders of magnitude)."""
    patch = TriangularBezier.canonical(2, TORUS_11, name="torus.11")
    a = power_coefficients(patch)
    lines = parabolic_lines(parabolic_polynomial(a))
    strips = [t for t in subdivide_along_parabolic_lines(lines) if _area(t) < 0.01
              and _contact(power_coefficients(patch.restrict(t)),
                              lines_in_triangle(lines, t))["edge"]]
    assert len(strips) == 1                       # the thin triangle with an edge on the line
    sub_a = power_coefficients(patch.restrict(strips[0]))
    contact = _contact(sub_a, lines_in_triangle(lines, strips[0]))
    cover = _angle_cover(_normal_polynomial(sub_a), sub_a, contact,
                            d_matrices(sub_a)[0])
    base = convolution(sub_a, cover, distance)[3]
    assert _pole_edge_regular(cover, base, relative_to="edge")
    assert not _pole_edge_regular(cover, base)
    pieces = eo.offset_patch(patch, distance)
    assert not any(p.meta.get("flags") for p in pieces) and len(pieces) <= 12
    assert_exact(patch, pieces, distance, steps=40)
    assert_covers(patch, pieces, distance, steps=30)


def random_quadratic(rng, kind):
    """A random quadratic patch of the given kind over a random triangle, in a random frame:
    elliptic (u, v, a u^2 + b uv + c v^2) with 4ac > b^2, hyperbolic with 4ac < b^2, or
    Example 2's surface (type iv, one parabolic line v = 0) over a triangle the line crosses."""
    if kind == "crossing":
        power = {(1, 0): [1, 0, 0], (2, 0): [0, 1, 0], (0, 1): [0, 1, 0], (0, 2): [0, 0, 1]}
        lo = rng.uniform(0.2, 0.6)
        triangle = [[rng.uniform(0.6, 1.2), -lo], [rng.uniform(-0.3, 0.3), rng.uniform(0.4, 0.8)],
                    [rng.uniform(-0.8, -0.4), -lo * rng.uniform(0.5, 1.0)]]
    else:
        a, c = rng.uniform(0.3, 1.5, 2)
        b = rng.uniform(0, 0.9) * 2 * np.sqrt(a * c)
        if kind == "hyperbolic":
            c = -c
            b = rng.uniform(-1.0, 1.0)
        power = {(1, 0): [1, 0, 0], (0, 1): [0, 1, 0], (2, 0): [0, 0, a], (1, 1): [0, 0, b],
                 (0, 2): [0, 0, c]}
        corner = rng.uniform(-0.3, 0.3, 2)
        triangle = [corner + [rng.uniform(0.3, 0.7), 0.0], corner + [0.0, rng.uniform(0.3, 0.7)],
                    corner]
    patch = power_patch(power, triangle, kind)
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return TriangularBezier.canonical(2, patch.points @ rotation.T * rng.uniform(0.5, 2.0),
                                      name=kind)


@settings(max_examples=6)
@given(st.sampled_from(["elliptic", "hyperbolic", "crossing"]), st.integers(0, 10 ** 6),
       st.sampled_from([1, -1]), st.floats(0.02, 0.3))
def test_random_quadratic_triangles_offset_exactly_on_the_side_asked(kind, seed, sign,
                                                                     distance):
    """Random elliptic, hyperbolic and parabolic-line-crossing quadratic triangles, both
    signs of d: every piece point inside its trim is at |d| from the patch at its base
    parameters, on the side of d along a_u x a_v; every a + d N of the triangle is covered;
    no piece without area."""
    patch = random_quadratic(np.random.default_rng(seed), kind)
    d = sign * distance * size_of(patch)
    pieces = eo.offset_patch(patch, d)
    assert not any(p.meta.get("flags") for p in pieces)
    assert_exact(patch, pieces, d, steps=40)
    assert_covers(patch, pieces, d, steps=30)


# ---------------------------------------------------------------- the fast helpers equal the
# plain versions they replace (the same arithmetic, so the same results)

def _support_triangle_loop(points, normals_angles):
    """The supporting-line triangle computed one vertex at a time (the plain version)."""
    n = np.column_stack([np.cos(normals_angles), np.sin(normals_angles)])
    h = (points @ n.T).max(axis=0)
    gaps = np.diff(np.sort(np.mod(normals_angles, 2 * np.pi)))
    if gaps.max() >= np.pi or 2 * np.pi - gaps.sum() >= np.pi:
        return None, np.inf
    vertices = np.empty((3, 2))
    for row, (a, b) in enumerate(((1, 2), (2, 0), (0, 1))):
        det = n[a, 0] * n[b, 1] - n[a, 1] * n[b, 0]
        if abs(det) < 1e-12:
            return None, np.inf
        vertices[row] = ((h[a] * n[b, 1] - h[b] * n[a, 1]) / det,
                         (n[a, 0] * h[b] - n[b, 0] * h[a]) / det)
    return vertices, _area(vertices)


point_sets = st.tuples(st.integers(0, 10 ** 6), st.integers(1, 300), st.floats(0.01, 10.0))


def random_points(seed, count, scale):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(count, 2)) * rng.uniform(0.1, 1.0, 2) * scale + rng.normal(size=2)


@settings(max_examples=40, deadline=None)
@given(point_sets, st.lists(st.floats(-7.0, 7.0), min_size=3, max_size=3),
       st.sampled_from([None, 0, 1, 2]))
def test_support_triangles_equal_the_one_at_a_time_version(points, angles, opposite):
    """Vertices and area of the batched _support_triangles equal the plain computation's,
    also with two normals opposite (no triangle) or at the same angle."""
    pts = random_points(*points)
    angles = np.array(angles)
    if opposite is not None:
        angles[1] = angles[0] + opposite * np.pi
    expected, area = _support_triangle_loop(pts, angles)
    vertices, got = _support_triangle(pts, angles)
    assert (vertices is None) == (expected is None)
    if expected is not None:
        assert np.allclose(vertices, expected, rtol=1e-12, atol=1e-12 * np.abs(pts).max())
        assert got == pytest.approx(area, rel=1e-10)


@settings(max_examples=30, deadline=None)
@given(point_sets, st.lists(st.floats(0.0, 2 * np.pi), min_size=3, max_size=3))
def test_pattern_search_ends_at_the_least_area_of_its_last_grid(points, start):
    """_pattern_search ends at angles whose triangle (computed vertex by vertex by
    _support_triangles) is the least of every trial triple around them at its last step, and
    no larger than where it started."""
    pts = random_points(*points)
    start = np.sort(np.array(start))
    _, started = _support_triangle(pts, start)
    got, step = _pattern_search(pts, start, np.pi / DIRECTIONS)
    _, area = _support_triangle(pts, got)
    assert area <= started
    if not np.isfinite(area):
        return
    offsets = np.arange(-PATTERN_REACH, PATTERN_REACH + 1) * step
    trials = got + np.stack(np.meshgrid(offsets, offsets, offsets, indexing="ij"),
                            axis=-1).reshape(-1, 3)
    _, areas = _support_triangles(pts, trials)
    assert areas.min() >= area * (1 - 1e-9) - 1e-14 * np.abs(pts).max() ** 2


@settings(max_examples=20, deadline=None)
@given(point_sets)
def test_minimal_enclosing_triangle_beats_every_direction_triple(points):
    """The triangle is no larger than the least of all triangles of supporting lines at the
    DIRECTIONS grid angles (each computed vertex by vertex by _support_triangles)."""
    pts = random_points(*points)
    vertices, angles = minimal_enclosing_triangle(pts)
    i, j, k = _triples()[:3]
    grid = np.arange(DIRECTIONS) * 2 * np.pi / DIRECTIONS
    _, areas = _support_triangles(pts, np.column_stack([grid[i], grid[j], grid[k]]))
    # (a single point: every triangle of area 0, ours 1e-32 from rounding)
    assert _area(vertices) <= areas.min() * (1 + 1e-9) + 1e-14 * np.abs(pts).max() ** 2


@settings(max_examples=20, deadline=None)
@given(point_sets)
def test_minimal_enclosing_triangle_contains_the_points(points):
    """Each point lies inside the triangle (on the inner side of its three lines), and the
    angles returned bound that triangle."""
    pts = random_points(*points)
    vertices, angles = minimal_enclosing_triangle(pts)
    size = np.abs(pts).max()
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    # line a passes through the vertices where it meets the other two: rows 1, 2, 0 of (a, b)
    offsets = np.sum(vertices[[1, 2, 0]] * normals, axis=1)
    assert np.all(pts @ normals.T <= offsets + 1e-9 * size)
    assert _area(vertices) == pytest.approx(_support_triangle(pts, angles)[1])


def _pmul_arrays(p, q):
    size = p.shape[0] + q.shape[0] - 1
    out = np.zeros((size, size))
    for i, j in zip(*np.nonzero(p)):
        out[i:i + q.shape[0], j:j + q.shape[1]] += p[i, j] * q
    return out


def _compose_linear_arrays(poly, map_u, map_v):
    def linear(c):
        out = np.zeros((2, 2))
        out[1, 0], out[0, 1], out[0, 0] = c
        return out
    size = poly.shape[0]
    out = np.zeros((size, size))
    pu, pv = [np.ones((1, 1))], [np.ones((1, 1))]
    for _ in range(size):
        pu.append(_pmul_arrays(pu[-1], linear(map_u)))
        pv.append(_pmul_arrays(pv[-1], linear(map_v)))
    for i in range(size):
        for j in range(size - i):
            if poly[i, j] != 0:
                term = poly[i, j] * _pmul_arrays(pu[i], pv[j])[:size, :size]
                out[:term.shape[0], :term.shape[1]] += term
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10 ** 6), st.floats(0.0, 0.6))
def test_power_form_products_in_plain_floats_equal_the_array_versions(seed, sparsity):
    rng = np.random.default_rng(seed)
    poly = rng.normal(size=(4, 4))
    i, j = np.indices(poly.shape)
    poly[(i + j > 3) | (rng.random((4, 4)) < sparsity)] = 0.0
    other = rng.normal(size=(3, 3))
    assert np.array_equal(_pmul(poly, other), _pmul_arrays(poly, other))
    map_u, map_v = rng.normal(size=3), rng.normal(size=3)
    composed = _compose_linear(poly, map_u, map_v)    # the multinomial form, to rounding
    reference = _compose_linear_arrays(poly, map_u, map_v)
    assert np.abs(composed - reference).max() <= 1e-14 * max(np.abs(reference).max(), 1.0)
    x, y = rng.normal(size=(2, 20))
    powers = np.arange(4)

    def values(c, a, b):
        return np.einsum("ij,ni,nj->n", c, a[:, None] ** powers, b[:, None] ** powers)
    u, v = map_u @ np.array([x, y, np.ones(20)]), map_v @ np.array([x, y, np.ones(20)])
    np.testing.assert_allclose(values(composed, x, y), values(poly, u, v), rtol=1e-12,
                               atol=1e-12 * np.abs(values(poly, u, v)).max())
    vectors = rng.normal(size=(3, 3, 3))   # trailing dimensions: the array version
    assert np.allclose(_pmul(vectors, other[..., None])[..., 1],
                       _pmul_arrays(vectors[..., 1], other), rtol=0, atol=1e-13)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10 ** 6), st.integers(3, 400), st.floats(0.01, 0.4))
def test_cap_centre_is_the_smallest_enclosing_cap(seed, count, spread):
    """For normals around a direction, no unit direction near _cap_centre's has a larger
    least value min(normals . c) (the smallest enclosing cap's centre maximises it), and it
    is at least that of a long Badoiu-Clarkson iteration towards the farthest normal."""
    rng = np.random.default_rng(seed)
    normals = _unit(rng.normal(size=(count, 3)) * rng.uniform(0.2, 1.0, 3) * spread
                    + np.array([0.0, 0.0, 1.0]))
    centre = _cap_centre(normals, normals[0])
    best = np.min(normals @ centre)
    assert np.isclose(np.linalg.norm(centre), 1.0)
    c = _unit(normals.mean(axis=0))
    for step in range(1, 2000):
        c = _unit(c + (normals[np.argmin(normals @ c)] - c) / (step + 1))
    assert best >= np.min(normals @ c) - 1e-12
    for radius in (1e-3, 1e-5):
        nearby = _unit(centre + radius * rng.normal(size=(200, 3)))
        assert np.max(np.min(nearby @ normals.T, axis=1)) <= best + 1e-12


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10 ** 6), st.integers(1, 20), st.floats(-8.0, -1.0), st.booleans())
def test_away_from_is_every_distance_above_the_radius(seed, count, exponent, on_lattice):
    """_away_from (distances only within each sample's window along one coordinate) equals
    the plain test: every distance from the sample to the points above the radius; also for
    points on the edges and corners, where whole edges of samples share a coordinate."""
    rng = np.random.default_rng(seed)
    points = rng.uniform(0.0, 1.0, (count, 2))
    if on_lattice:
        points = np.round(points * 4) / 4
    samples = _edge_samples(64, True)
    radius = 10.0 ** exponent
    expected = np.all(np.linalg.norm(samples[:, None] - points[None], axis=2) > radius, axis=1)
    assert np.array_equal(_away_from(samples, points, radius), expected)


def _singular_point_search(a):
    """_singular_point without its Lipschitz shortcut (Gauss-Newton from the lattice)."""
    normal = _normal_polynomial(a)
    s, t = _lattice(SINGULAR_LATTICE)
    s, t = np.concatenate([s, [0, 1, 0]]), np.concatenate([t, [0, 0, 1]])
    values = np.linalg.norm(normal(s, t), axis=1)
    start = np.argsort(values)[:4]
    u, v = s[start], t[start]
    for _ in range(30):
        au = 2 * a["20"] * u[:, None] + a["11"] * v[:, None] + a["10"]
        av = a["11"] * u[:, None] + 2 * a["02"] * v[:, None] + a["01"]
        n = np.cross(au, av)
        nu, nv = _normal_derivatives(a, u, v)
        jtj = np.array([[np.sum(nu * nu, 1), np.sum(nu * nv, 1)],
                        [np.sum(nu * nv, 1), np.sum(nv * nv, 1)]]).transpose(2, 0, 1)
        jtr = -np.column_stack([np.sum(nu * n, 1), np.sum(nv * n, 1)])
        step = (np.linalg.pinv(jtj) @ jtr[..., None])[..., 0]
        u = np.clip(u + step[:, 0], 0, 1)
        v = np.clip(v + step[:, 1], 0, 1 - u)
    left = np.linalg.norm(normal(u, v), axis=1)
    best = np.argmin(left)
    return np.array([u[best], v[best]]) if left[best] < 1e-9 * values.max() else None


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10 ** 6), st.sampled_from(["random", "corner"]))
def test_singular_point_shortcut_keeps_the_answer(seed, kind):
    """The Lipschitz bound that skips the search only skips it where the search finds
    nothing: the same answer as the search alone, for random patches and for patches with a
    singular point at a corner."""
    rng = np.random.default_rng(seed)
    points = rng.normal(size=(6, 3))
    if kind == "corner":       # a_u = 2 (p101 - p002) parallel to a_v = 2 (p011 - p002)
        points[3] = points[5] + rng.uniform(-2.0, 2.0) * (points[4] - points[5])
    a = power_coefficients(TriangularBezier.canonical(2, points))
    expected, got = _singular_point_search(a), _singular_point(a)
    assert (expected is None) == (got is None)
    if got is not None:
        assert np.array_equal(got, expected)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10 ** 6), st.integers(10, 60))
def test_row_ends_bound_the_same_triangles_as_the_whole_lattice_set(seed, resolution):
    """_trimmed_pieces' enclosing triangle from the first and last point of each lattice row
    equals the one from all the lattice points inside the trim."""
    rng = np.random.default_rng(seed)
    s, t = _lattice(resolution)
    centre, radius = rng.uniform(0.2, 0.5, 2), rng.uniform(0.05, 0.4)
    inside = np.hypot(s - centre[0], (t - centre[1]) * rng.uniform(0.5, 2)) < radius
    if inside.sum() < 3:
        return
    points = np.column_stack([s[inside], t[inside]])
    ends = _row_ends(points)
    assert len(ends) <= len(points) and {tuple(p) for p in ends} <= {tuple(p) for p in points}
    angles = rng.uniform(0, 2 * np.pi, (50, 3))
    assert np.array_equal(_support_values(points, np.cos(angles), np.sin(angles)),
                          _support_values(ends, np.cos(angles), np.sin(angles)))


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10 ** 6))
def test_balanced_angle_covers_the_same_region_with_the_same_normals(seed):
    """_balanced_angle reparameterises an angle cover: each point of the original maps to a
    point of the balanced one's (s, t) triangle with the same normal b, and back."""
    rng = np.random.default_rng(seed)
    pole = _unit(rng.normal(size=3))
    frame = _frame(pole)
    lo = rng.uniform(0, 2 * np.pi)
    hi = lo + rng.uniform(0.2, 2.5)
    e1, e2 = np.array([np.cos(lo), np.sin(lo)]), np.array([np.cos(hi), np.sin(hi)])
    vertex = rng.normal(size=2) * 10 ** rng.uniform(0, 3)
    cover = Cover("angle", pole, np.array(frame), [e1, e2, vertex], [0.0, 0.0, 1.0])
    balanced = _balanced_angle(cover)
    s, t = lattice(12)
    keep = s + t < 1 - 1e-3
    s, t = s[keep], t[keep]
    bn, wb = sphere_numerators(cover)
    normals = evaluate_bernstein(bn, 2, s, t) / evaluate_bernstein(wb, 2, s, t)[:, None]
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    s2, t2 = cover_coordinates(balanced, normals)
    assert np.all(s2 >= -1e-9) and np.all(t2 >= -1e-9) and np.all(s2 + t2 <= 1 + 1e-9)
    bn2, wb2 = sphere_numerators(balanced)
    again = evaluate_bernstein(bn2, 2, s2, t2) / evaluate_bernstein(wb2, 2, s2,
                                                                          t2)[:, None]
    np.testing.assert_allclose(again, normals, atol=1e-9)
    back = cover_coordinates(cover, again)   # (the stereographic image is far out: 1e-5)
    np.testing.assert_allclose(np.column_stack(back), np.column_stack([s, t]), atol=1e-5)


# Blender's torus, triangle 21: Algorithm 1 leaves a needle (area 4e-6, width 5e-6 of its
# length) along a parabolic line next to the edge u + v = 1
TORUS_21 = [[0.012414282094129592, -0.7306301178337562, 0.2407607495361958],
            [0.7146848188037119, -0.7102367795785934, 0.2382282966178385],
            [0.7146848236713252, 4.956581811654814e-10, 0.2382282971638272],
            [0.36326939520565243, -0.8409671624186879, 0.23949452307701713],
            [0.8353535003990911, -0.35511838913624333, 0.23822829689083286],
            [0.6615401730608969, -0.6585705960301642, 0.1803388604637192]]


def test_aspect_of_triangles():
    assert _aspect(IDENTITY_TRIANGLE) == pytest.approx(0.5)
    assert _aspect([[0, 0], [1, 0], [0.5, np.sqrt(3) / 2]]) == pytest.approx(np.sqrt(3) / 2)
    assert _aspect([[0, 0], [1, 0], [0.5, 1e-7]]) == pytest.approx(1e-7)
    assert _aspect([[0, 0], [0, 0], [0, 0]]) == 0.0


def test_a_needle_without_a_cover_is_left_out_at_once_and_flagged():
    """The needle's reparameterisation (36) misses its (u, v) by 2e-4 (its cover checks fail)
    and its quarters are needles of its shape: it is left out without splitting (before: 256
    quarters at depth 4 tried, 7 s), flagged; the rest is exact and the offset complete on
    a lattice of the triangle."""
    patch = TriangularBezier.canonical(2, TORUS_21, name="torus.21")
    pieces = eo.offset_patch(patch, 0.1)
    flags = {flag for p in pieces for flag in p.meta.get("flags", [])}
    assert len(flags) == 1 and "1 needle(s)" in flags.pop()
    assert_exact(patch, pieces, 0.1, steps=40)
    assert_covers(patch, pieces, 0.1, steps=30)
