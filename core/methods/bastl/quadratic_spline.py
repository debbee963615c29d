"""C1 piecewise quadratic splines on the criss-cross (type-2) triangulation (the Zwart-Powell
basis, 4 m n triangles), and the least-squares approximation of a surface by them.
Paper: Bastl et al., Sec. 5, Eq. 41 (Fig. 8). Notes: docs/methods/bastl.md.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...geometry import nearest
from ..fitting import refined_where_it_matters
from ...splines.bspline import BSplineSurface, bounding_box_diagonal, check_normals
from ...errors import InputError
from ...splines.triangular import (TriangularBezier, bernstein_values, canonical_indices,
                                   lattice_points)
from ...splines.types import (Array, ArrayLike, Derivatives, Indices, Mask, Matrix, Parameters,
                              Points, Rectangle, Values)

DEFAULT_GRID = (3, 3)
MAX_GRID = 48            # cells per direction (the normal equations are solved densely)
FIT_RESOLUTION = 6       # least-squares samples: centroids of 6 x 6 sub-triangles per triangle
ERROR_RESOLUTION = 12    # error samples: barycentric grid with 12 steps per triangle edge
EDGE_MATCH = 1e-12       # an edge is a pole / two edges are a seam within this share of the size
REFINE_SHARE = 0.8       # the adaptive grid aims below this share of the tolerance (sampled)
DEVIATION_RESOLUTION = 8  # lattice steps per triangle edge of the adaptive grid's measure
STALL_RATIO = 0.9        # a refinement step that keeps this share of the deviation: stop
FIT_CHUNK = 32768        # samples per chunk of the normal-equation assembly

# (poles, seams) of edge_conditions: {'u0': point, ...} of the collapsed edges, [('u0', 'u1')]
EdgeConditions = tuple[dict[str, Points], list[tuple[str, str]]]

# Corners of a cell relative to its lower-left corner, counter-clockwise; triangle k joins
# corners k and k + 1 to the centre.
_CORNERS = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
_CENTRE = np.array([0.5, 0.5])
# The 3 x 3 ZP elements whose support meets a cell: centres at offsets (di, dj) from its centre.
_NEIGHBOURS = np.array([(di, dj) for dj in (-1, 0, 1) for di in (-1, 0, 1)])


def zp_ordinate(dx: ArrayLike, dy: ArrayLike) -> Values:
    """Bezier ordinate of the ZP element at domain points (dx, dy) from its centre (the table
    of docs/methods/bastl.md, quadratic_spline.py: the ZP element's Bezier net), for offsets
    that are domain points of the criss-cross mesh."""
    ax, ay = np.abs(dx), np.abs(dy)
    total = ax + ay
    eps = 1e-9
    return np.where(total <= 0.5 + eps, 0.5,
                    np.where(total <= 1.0 + eps,
                             np.where(np.maximum(ax, ay) >= 1.0 - eps, 0.125, 0.25), 0.0))


def _triangle_vertices_in_cell():
    """(4, 3, 2): the vertices T0, T1, T2 of a cell's 4 triangles in cell units."""
    return np.array([[_CORNERS[k], _CORNERS[(k + 1) % 4], _CENTRE] for k in range(4)])


def _domain_points_in_cell():
    """(4, 6, 2): each triangle's 6 Bezier domain points (canonical order: T0, (T0+T1)/2, T1,
    (T0+T2)/2, (T1+T2)/2, T2), i.e. sum of i T0 + j T1 + k T2 over 2 for (i, j, k)."""
    bary = canonical_indices(2) / 2.0
    return np.einsum("ln,knd->kld", bary, _triangle_vertices_in_cell())


# (4, 6, 9): ordinate of the 9 neighbouring ZP elements at each triangle's domain points. The
# same for every cell: the ZP elements are translates of one another.
_LOCAL_ORDINATES = zp_ordinate(
    _domain_points_in_cell()[:, :, None, 0] - (_CENTRE[0] + _NEIGHBOURS[None, None, :, 0]),
    _domain_points_in_cell()[:, :, None, 1] - (_CENTRE[1] + _NEIGHBOURS[None, None, :, 1]))


def _check_grid(grid):
    try:
        m, n = (int(x) for x in grid)
        exact = all(float(x) == int(x) for x in grid) and len(tuple(grid)) == 2
    except (TypeError, ValueError):
        raise InputError(f"grid must be two cell counts (m, n), got {grid!r}") from None
    if not exact or not (1 <= m <= MAX_GRID and 1 <= n <= MAX_GRID):
        raise InputError(f"grid must be two whole cell counts between 1 and {MAX_GRID}, "
                         f"got {grid!r}")
    return m, n


class CrissCrossSpline:
    """The spline space S (docs/methods/bastl.md, quadratic_spline.py) on an m x n grid of
    the rectangle `domain` ((u0, u1), (v0, v1)), with its ZP basis.

    The grid is uniform: on a graded grid mapped from grid units cell by cell, the surface
    itself would have kinks in grid units where the cell size changes, which a C1 spline
    there only approximates to first order (tried: Blender's sphere came out worse at 48 x 48
    graded than at 8 x 8 uniform); `adaptive_grid` chooses m and n instead."""

    def __init__(self, grid: tuple[int, int], domain: Rectangle = ((0.0, 1.0), (0.0, 1.0))) -> None:
        self.m, self.n = _check_grid(grid)
        (self.u0, self.u1), (self.v0, self.v1) = [(float(a), float(b)) for a, b in domain]
        if not (self.u0 < self.u1 and self.v0 < self.v1):
            raise InputError(f"spline domain must be a non-empty rectangle, got {domain!r}")
        m, n = self.m, self.n
        cells = np.array([(i, j) for j in range(n) for i in range(m)])  # u runs fastest
        self.cells = np.repeat(cells, 4, axis=0)                        # (4mn, 2)
        # ZP element (a, b), centre (a + 1/2, b + 1/2), a = -1..m, b = -1..n, has the number
        # (b + 1)(m + 2) + (a + 1); the last one, (m, n), is the dropped one.
        centres = cells[:, None, :] + _NEIGHBOURS[None, :, :]           # (mn, 9, 2)
        self.elements = np.repeat((centres[..., 1] + 1) * (m + 2) + centres[..., 0] + 1, 4,
                                  axis=0).reshape(4 * m * n, 9)
        self.local_ordinates = np.tile(_LOCAL_ORDINATES, (m * n, 1, 1))  # (4mn, 6, 9)

    # -------------------------------------------------------- sizes and geometry

    @property
    def element_count(self) -> int:
        """Number of ZP elements meeting the domain: (m + 2)(n + 2)."""
        return (self.m + 2) * (self.n + 2)

    @property
    def dimension(self) -> int:
        """Dimension of the spline space: (m + 2)(n + 2) - 1 (Bastl Section 5)."""
        return self.element_count - 1

    @property
    def triangle_count(self) -> int:
        return 4 * self.m * self.n

    def to_domain(self, points: ArrayLike) -> Parameters:
        """Grid units (cell size 1) -> the (u, v) of the domain rectangle."""
        points = np.asarray(points, dtype=float)
        scale = np.array([(self.u1 - self.u0) / self.m, (self.v1 - self.v0) / self.n])
        return np.array([self.u0, self.v0]) + points * scale

    def to_grid(self, u: ArrayLike, v: ArrayLike) -> tuple[Values, Values]:
        """The (u, v) of the domain -> grid units (x, y), the inverse of to_domain."""
        return ((np.ravel(np.asarray(u, dtype=float)) - self.u0) / (self.u1 - self.u0) * self.m,
                (np.ravel(np.asarray(v, dtype=float)) - self.v0) / (self.v1 - self.v0) * self.n)

    def triangles(self) -> Array:
        """(4mn, 3, 2): the vertices T0, T1, T2 of every triangle in (u, v), in the triangle
        order (docs/methods/bastl.md, quadratic_spline.py: triangle order)."""
        return self.to_domain(self.cells[:, None, :]
                              + np.tile(_triangle_vertices_in_cell(), (self.m * self.n, 1, 1)))

    # -------------------------------------------------------- basis

    def element_ordinates(self) -> Array:
        """(4mn, 6, (m+2)(n+2)): every ZP element's Bezier ordinates on every triangle."""
        out = np.zeros((self.triangle_count, 6, self.element_count))
        rows = np.arange(self.triangle_count)[:, None, None]
        cols = np.arange(6)[None, :, None]
        out[rows, cols, self.elements[:, None, :]] = self.local_ordinates
        return out

    def element_dependency(self) -> Values:
        """The relation's coefficients (-1)^(a+b) over the (m+2)(n+2) elements (a, b)."""
        a, b = np.meshgrid(np.arange(-1, self.m + 1), np.arange(-1, self.n + 1))
        return ((-1.0) ** (a + b)).ravel()

    def _element_coefficients(self, coefficients):
        """Basis coefficients (dimension, c) -> element coefficients (the dropped one 0)."""
        coefficients = np.asarray(coefficients, dtype=float)
        if coefficients.shape[0] == self.dimension:
            pad = np.zeros((1,) + coefficients.shape[1:])
            coefficients = np.concatenate([coefficients, pad])
        if coefficients.shape[0] != self.element_count:
            raise ValueError(f"need {self.dimension} basis or {self.element_count} element "
                             f"coefficients, got {coefficients.shape[0]}")
        return coefficients

    def ordinates(self, coefficients: ArrayLike) -> Array:
        """Bezier ordinates (4mn, 6, c) of the spline sum c_ab ZP_ab on every triangle, from
        basis coefficients (dimension, c) or element coefficients ((m+2)(n+2), c)."""
        coefficients = self._element_coefficients(coefficients)
        return np.einsum("tle,te...->tl...", self.local_ordinates, coefficients[self.elements])

    def locate(self, u: ArrayLike, v: ArrayLike) -> tuple[Indices, Values, Values]:
        """(triangle index, s, t) of each (u, v) of the domain (points on edges: either side)."""
        x, y = self.to_grid(u, v)
        i = np.clip(np.floor(x), 0, self.m - 1).astype(int)
        j = np.clip(np.floor(y), 0, self.n - 1).astype(int)
        dx, dy = x - i - 0.5, y - j - 0.5
        # The diagonals split the cell: bottom |dx| <= -dy, right dx >= |dy|, top, left.
        k = np.where(dy <= -np.abs(dx), 0, np.where(dx >= np.abs(dy), 1,
                                                    np.where(dy >= np.abs(dx), 2, 3)))
        triangle = 4 * (j * self.m + i) + k
        verts = _triangle_vertices_in_cell()[k]                          # (N, 3, 2)
        local = np.column_stack([dx, dy]) + _CENTRE
        e0, e1 = verts[:, 0] - verts[:, 2], verts[:, 1] - verts[:, 2]
        rhs = local - verts[:, 2]
        det = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
        s = (rhs[:, 0] * e1[:, 1] - rhs[:, 1] * e1[:, 0]) / det
        t = (e0[:, 0] * rhs[:, 1] - e0[:, 1] * rhs[:, 0]) / det
        return triangle, s, t

    def _local_values(self, triangle, s, t):
        """(N, 9): the 9 ZP elements meeting each point's triangle (`self.elements`) at the
        point: its Bernstein values times the triangle type's local ordinates."""
        bernstein = bernstein_values(2, s, t)
        kind = triangle % 4
        values = np.empty((len(triangle), len(_NEIGHBOURS)))
        for k in range(4):  # the four triangle types of a cell
            values[kind == k] = bernstein[kind == k] @ _LOCAL_ORDINATES[k]
        return values

    def basis_matrix(self, u: ArrayLike, v: ArrayLike) -> Matrix:
        """(N, dimension): every basis function at every (u, v), dense (for small problems and
        tests; `fit` works on `sample_terms`)."""
        triangle, s, t = self.locate(u, v)
        matrix = np.zeros((len(triangle), self.element_count))
        matrix[np.arange(len(triangle))[:, None], self.elements[triangle]] = \
            self._local_values(triangle, s, t)
        return matrix[:, :self.dimension]

    # -------------------------------------------------------- least squares, patches

    def sample_terms(self, u: ArrayLike, v: ArrayLike) -> tuple[Indices, Array]:
        """(elements (N, 9), values (N, 9)): the ZP elements meeting each sample's triangle and
        their values there: the nonzero entries of the basis matrix, row by row."""
        triangle, s, t = self.locate(u, v)
        return self.elements[triangle], self._local_values(triangle, s, t)

    def gram_matrix(self, elements: Indices, local: Array) -> Matrix:
        """Gram matrix over all (m+2)(n+2) elements of the least squares at the samples whose
        terms are given (`sample_terms`): each sample's 9 x 9 local products summed by
        np.bincount, in chunks of samples (no dense basis matrix)."""
        count = self.element_count
        gram = np.zeros(count * count)
        for lo in range(0, len(elements), FIT_CHUNK):
            el, lv = elements[lo:lo + FIT_CHUNK], local[lo:lo + FIT_CHUNK]
            pairs = (el[:, :, None] * count + el[:, None, :]).ravel()
            gram += np.bincount(pairs, (lv[:, :, None] * lv[:, None, :]).ravel(),
                                minlength=count * count)
        return gram.reshape(count, count)

    def right_hand_sides(self, elements: Indices, local: Array, values: Array) -> Array:
        """(element_count, c): the basis matrix transposed times `values` (N, c)."""
        return np.stack([np.bincount(elements.ravel(), (local * column[:, None]).ravel(),
                                     minlength=self.element_count)
                         for column in values.T], axis=1)

    def fit(self, u: ArrayLike, v: ArrayLike, values: ArrayLike,
            constraints: tuple[Matrix, Array] | None = None) -> Array:
        """Least-squares coefficients (dimension, c) of the spline closest to `values` (N, c)
        at the (u, v): Bastl Eq. (41) with the integral replaced by the sample sum.

        The normal equations over the basis (the dropped element's row and column removed) are
        solved by Cholesky, then refined once on the residual (iterative refinement: the
        squared condition number of the normal equations costs nothing then).

        constraints: (C, g), rows C (k, dimension) of linear conditions C c = g (k, c) held
        exactly (`edge_rows`: an edge kept collapsed, a seam kept closed), by the null-space
        method: c = c0 + N z with c0 the least-norm solution of C c = g and N an orthonormal
        basis of C's null space (both from its SVD), z the least squares in N's span."""
        u, v = np.ravel(u), np.ravel(v)
        values = np.asarray(values, dtype=float).reshape(len(u), -1)
        elements, local = self.sample_terms(u, v)
        gram = self.gram_matrix(elements, local)[:self.dimension, :self.dimension]
        if constraints is not None:
            return self._constrained_fit(gram, elements, local, values, *constraints)
        try:
            lower = np.linalg.cholesky(gram)
        except np.linalg.LinAlgError:
            raise self._underdetermined(len(u)) from None

        def solve(right):
            return np.linalg.solve(lower.T, np.linalg.solve(lower, right[:self.dimension]))

        coefficients = solve(self.right_hand_sides(elements, local, values))
        return coefficients + solve(self.right_hand_sides(elements, local,
                                                          self._residual(elements, local,
                                                                         values, coefficients)))

    def _underdetermined(self, count):
        return InputError(f"quadratic spline fit: the {count} samples leave the "
                          f"{self.dimension}-dimensional space underdetermined")

    def _residual(self, elements, local, values, coefficients):
        full = self._element_coefficients(coefficients)
        return values - np.einsum("ne,nec->nc", local, full[elements])

    def _constrained_fit(self, gram, elements, local, values, rows, targets):
        left, sigma, vt = np.linalg.svd(rows, full_matrices=True)
        rank = int(np.count_nonzero(sigma > 1e-10 * sigma[0])) if len(sigma) else 0
        range_basis, null_basis = vt[:rank].T, vt[rank:].T
        particular = range_basis @ ((left[:, :rank].T @ targets) / sigma[:rank, None])
        reduced = null_basis.T @ gram @ null_basis
        try:
            lower = np.linalg.cholesky(reduced)
        except np.linalg.LinAlgError:
            raise self._underdetermined(len(elements)) from None

        def solve(right):  # the least squares in the null space, from A^T r of a residual r
            z = np.linalg.solve(lower.T, np.linalg.solve(lower, null_basis.T @ right))
            return null_basis @ z

        def normal_rhs(coefficients):
            residual = self._residual(elements, local, values, coefficients)
            return self.right_hand_sides(elements, local, residual)[:self.dimension]

        coefficients = particular + solve(normal_rhs(particular))
        return coefficients + solve(normal_rhs(coefficients))

    # Edges of the domain: the triangle type of a cell on it (k of the triangle order,
    # docs/methods/bastl.md, quadratic_spline.py),
    # and whether its T0 -> T1 runs backwards along the edge (the top and left ones do).
    _EDGE_TRIANGLES = {"u0": (3, True), "u1": (1, False), "v0": (0, False), "v1": (2, True)}

    def _edge_triangles(self, edge):
        """The triangles with a side on one edge of the domain, in increasing order of the
        parameter along it, and whether their T0 -> T1 runs backwards along it."""
        kind, backwards = self._EDGE_TRIANGLES[edge]
        along_u = edge in ("v0", "v1")
        fixed, moving = (1, 0) if along_u else (0, 1)  # the cell coordinate fixed on the edge
        row = 0 if edge.endswith("0") else (self.n if along_u else self.m) - 1
        triangles = np.flatnonzero((self.cells[:, fixed] == row)
                                   & (np.arange(self.triangle_count) % 4 == kind))
        return triangles[np.argsort(self.cells[triangles, moving])], backwards

    def _ordinate_rows(self, triangles, points):
        """(len(triangles), dimension): the ordinate `points[k]` (canonical position 0..5) of
        triangle k as a linear function of the basis coefficients."""
        rows = np.zeros((len(triangles), self.element_count))
        np.add.at(rows, (np.arange(len(triangles))[:, None], self.elements[triangles]),
                  self.local_ordinates[triangles, points])
        return rows[:, :self.dimension]

    def edge_rows(self, edge: str) -> tuple[Matrix, Parameters]:
        """(rows (2 c + 1, dimension), parameters (2 c + 1,)): the spline's Bezier ordinates
        at the 2 c + 1 domain points along one edge of the domain ('u0', 'u1', 'v0' or 'v1',
        c its cells), as linear functions of the basis coefficients, in increasing order of
        the parameter along the edge (which the ordinates' values are taken at). The spline's
        restriction to the edge is the C1 quadratic curve with these ordinates, so equal
        ordinates mean equal curves."""
        triangles, backwards = self._edge_triangles(edge)
        rows = np.zeros((2 * len(triangles) + 1, self.element_count))
        position = np.arange(len(triangles))
        for point in range(3):  # the edge's domain points T0, (T0 + T1) / 2, T1 of every cell
            k = 2 * position + (2 - point if backwards else point)
            rows[k[:, None], self.elements[triangles]] = self.local_ordinates[triangles, point]
        along_u = edge in ("v0", "v1")
        low, high = (self.u0, self.u1) if along_u else (self.v0, self.v1)
        return rows[:, :self.dimension], np.linspace(low, high, 2 * len(triangles) + 1)

    def seam_rows(self, a: str, b: str) -> Matrix:
        """Rows R (dimension columns) with R c = 0 exactly when the spline closes C1 across
        the seam of the opposite edges a, b (the surface's S(a) = S(b)): the two edges'
        ordinates equal (C0, edge_rows), and across it, as across an interior edge, the
        triangles on the two sides (mirror images in grid units: the apex T2' = T0 + T1 - T2)
        joined by the C1 conditions of quadratic Bezier triangles (Farin, smoothness across a
        common edge): b'_101 = b_200 + b_110 - b_101 at each end of every cell side, b' the
        ordinates of the other side's triangle. A closed surface then has a periodic spline,
        with no crease at the seam, and as symmetric as the surface (Blender's sphere and
        torus: every quarter turn about the axis)."""
        rows = [self.edge_rows(a)[0] - self.edge_rows(b)[0]]
        (first, back_a), (second, back_b) = self._edge_triangles(a), self._edge_triangles(b)
        for end in (0, 1):       # the lower and the upper end of each cell side along the seam
            end_a = (0, 2)[end] if not back_a else (2, 0)[end]
            inner_a = (3, 4)[end] if not back_a else (4, 3)[end]
            inner_b = (3, 4)[end] if not back_b else (4, 3)[end]
            rows.append(self._ordinate_rows(first, np.full(len(first), inner_a))
                        + self._ordinate_rows(second, np.full(len(second), inner_b))
                        - self._ordinate_rows(first, np.full(len(first), end_a))
                        - self._ordinate_rows(first, np.full(len(first), 1)))
        return np.concatenate(rows)

    def quadrature_points(self, resolution: int = FIT_RESOLUTION) -> tuple[Parameters, Parameters]:
        """(u, v) of the composite centroid rule: the centroids of the resolution^2 equal
        sub-triangles of every triangle (equal weights: all triangles have equal area)."""
        bary = _centroid_rule(resolution)
        points = np.einsum("sk,tkd->tsd", bary, self.triangles())
        return points[..., 0].ravel(), points[..., 1].ravel()

    def patches(self, coefficients: ArrayLike, name: str = "spline",
                meta: dict | None = None) -> list[TriangularBezier]:
        """One quadratic TriangularBezier per triangle (in the triangle order)."""
        ordinates = self.ordinates(coefficients)
        triangles = self.triangles()
        result = []
        for index in range(self.triangle_count):
            patch_meta = dict(meta or {})
            patch_meta.update(triangle=index, cell=[int(c) for c in self.cells[index]],
                              domain_triangle=triangles[index].tolist())
            result.append(TriangularBezier.canonical(2, ordinates[index],
                                                     name=f"{name}.{index}", meta=patch_meta))
        return result


def _centroid_rule(resolution):
    """Barycentric centroids (r^2, 3) of the r^2 sub-triangles of the barycentric grid."""
    r = int(resolution)
    up = [(i + 1 / 3, j + 1 / 3) for j in range(r) for i in range(r - j)]
    down = [(i + 2 / 3, j + 2 / 3) for j in range(r - 1) for i in range(r - 1 - j)]
    st = np.array(up + down) / r
    return np.column_stack([st, 1.0 - st.sum(axis=1)])


# ---------------------------------------------------------------- the surface approximation

def _spans(knots, degree):
    """(number of non-empty knot spans, whether they are all equally long)."""
    inner = np.unique(knots[degree:len(knots) - degree])
    lengths = np.diff(inner)
    return len(lengths), bool(np.ptp(lengths) <= 1e-9 * (inner[-1] - inner[0]))


def default_grid(surface: BSplineSurface) -> tuple[int, int]:
    """The non-empty knot spans of the surface in each direction, at least 3 (clamped to
    MAX_GRID): the spline then has about as many unknowns as the surface has spans."""
    return tuple(min(max(_spans(knots, degree)[0], DEFAULT_GRID[0]), MAX_GRID)
                 for knots, degree in zip(surface.knots, surface.degree))


def _finer_count(count, factor, spans):
    """A cell count at least `factor` times `count` (and one more), a multiple of the knot
    spans where they are equal (spans[1]): then every knot is a grid line, and no cell holds
    a knot where the surface's parameterisation may have a kink (the rational circle's double
    knots: Blender's torus deviates 0.021 at 10 x 10 cells, 0.008 at 12 x 12)."""
    wanted = max(int(np.ceil(count * factor)), count + 1)
    number, equal = spans
    if equal and number > 0:
        wanted = int(np.ceil(wanted / number)) * number
    return min(wanted, MAX_GRID)


def _check_surface(surface):
    if not isinstance(surface, BSplineSurface):
        raise InputError(f"{getattr(surface, 'name', surface)!r}: the quadratic spline "
                         f"approximation needs a B-spline surface, got "
                         f"{type(surface).__name__}")
    check_normals(surface)  # a degenerate surface (an object scaled to 0) has no offsets


def edge_conditions(surface: BSplineSurface, samples: int = 33) -> EdgeConditions:
    """What the spline must keep of the surface's boundary: the edges collapsed to a point
    (a pole: {'u0': point, ...}) and the seams (('u0', 'u1') where S(u0, v) = S(u1, v)), each
    judged on `samples` points of the edge within EDGE_MATCH of the surface's size.

    A spline fitted freely near a pole does not collapse: its S_v there is a small vector of
    no particular direction, and its normal turns over in a thin band along the edge, whose
    exact offset is then a bulb 2 d from the surface's (Blender's sphere: 0.99 at d = 0.5 on
    every grid). Kept collapsed, S - P vanishes on the edge's line, S_v = (u - u0) L_v, and the
    normal (u - u0) L x L_v keeps the surface's side up to the edge. A seam kept closed makes
    the two sides of a closed surface meet C1 (seam_rows) instead of leaving a gap (the free
    fit: 0.045 on Blender's sphere) or a crease (closed C0 only, as before)."""
    (u0, u1), (v0, v1) = surface.domain
    size = bounding_box_diagonal(surface) or 1.0
    along = np.linspace(0.0, 1.0, samples)
    lines = {"u0": (np.full(samples, u0), v0 + along * (v1 - v0)),
             "u1": (np.full(samples, u1), v0 + along * (v1 - v0)),
             "v0": (u0 + along * (u1 - u0), np.full(samples, v0)),
             "v1": (u0 + along * (u1 - u0), np.full(samples, v1))}
    points = {edge: surface.evaluate(*line) for edge, line in lines.items()}
    poles = {edge: p.mean(axis=0) for edge, p in points.items()
             if np.max(np.linalg.norm(p - p.mean(axis=0), axis=1)) <= EDGE_MATCH * size}
    seams = [(a, b) for a, b in (("u0", "u1"), ("v0", "v1"))
             if a not in poles and b not in poles
             and np.max(np.linalg.norm(points[a] - points[b], axis=1)) <= EDGE_MATCH * size]
    return poles, seams


def edge_constraints(space: CrissCrossSpline, poles: dict[str, Points],
                     seams: Sequence[tuple[str, str]]) -> tuple[Matrix, Array] | None:
    """(C, g) for CrissCrossSpline.fit: each pole edge's ordinates equal to its point, each
    seam closed C1 (seam_rows); None when there are none."""
    rows, targets = [], []
    for edge, point in poles.items():
        block, _ = space.edge_rows(edge)
        rows.append(block)
        targets.append(np.tile(point, (len(block), 1)))
    for a, b in seams:
        rows.append(space.seam_rows(a, b))
        targets.append(np.zeros((len(rows[-1]), 3)))
    if not rows:
        return None
    return np.concatenate(rows), np.concatenate(targets)


def fit_surface(surface: BSplineSurface, space: CrissCrossSpline,
                conditions: EdgeConditions) -> Array:
    """The basis coefficients (dimension, 3) of the least-squares spline of `surface` in
    `space` (Eq. 41 over the composite centroid rule in grid units: FIT_RESOLUTION^2 samples
    per triangle, equal weights, so a finer cell weighs as much as a coarse one), keeping the
    surface's poles and seams (`edge_conditions`)."""
    u, v = space.quadrature_points()
    return space.fit(u, v, surface.evaluate(u, v), edge_constraints(space, *conditions))


def offset_deviations(surface: BSplineSurface, space: CrissCrossSpline, coefficients: Array,
                      distance: float, resolution: int = DEVIATION_RESOLUTION) -> Values:
    """Per triangle, the distance between the exact offset A = Q + d n_Q of the spline (what
    the exact method's pieces make up) and the exact offset O = S + d n_S of the surface, both
    ways, over a barycentric lattice of `resolution` steps: each A(u, v) to its nearest point
    of O and each O(u, v) to its nearest point of A (nearest.distances on the offsets,
    from the same (u, v)). Sampled: the tolerance's own measure (DESIGN.md), about half the
    same-parameter |A(u, v) - O(u, v)| on a sphere (the spline's parameters drift along the
    surface, which is no distance), so the grid that meets a tolerance is about 2.5 x coarser.
    With distance 0 it is the spline's distance from the surface."""
    s, t = lattice_points(resolution)
    bary = np.column_stack([s, t, 1.0 - s - t])
    corners = space.triangles()                                             # (T, 3, 2)
    uv = np.einsum("lk,tkd->tld", bary, corners).reshape(-1, 2)
    spline = SplineSurface.of_space(space, coefficients)
    from_spline = nearest.offset_points(spline, distance, uv[:, 0], uv[:, 1])
    from_surface = nearest.offset_points(surface, distance, uv[:, 0], uv[:, 1])

    ways = ((surface, from_spline), (spline, from_surface))
    # one Gauss-Newton step both ways from the same (u, v): upper bounds of the distances (a
    # foot point never moves farther), close to them; then the steps to the end only where a
    # point can be the largest of its triangle (fitting.refined_where_it_matters by rows)
    first = [nearest.distances(onto, points, uv, distance, steps=1) for onto, points in ways]

    def worst(index):
        return np.maximum(*(nearest.distances(onto, points[index], feet[index], distance)[0]
                            for (onto, points), (_, feet) in zip(ways, first)))
    bounds = np.maximum(first[0][0], first[1][0])
    return refined_where_it_matters(bounds, worst, rows=len(corners)).reshape(
        len(corners), -1).max(axis=1)


def adaptive_grid(surface: BSplineSurface, tolerance: float, distance: float,
                  conditions: EdgeConditions) -> tuple[CrissCrossSpline, Array, Values]:
    """(space, coefficients, deviations per triangle): the uniform grid made finer from
    `default_grid` until the exact offset of the spline lies within REFINE_SHARE x tolerance
    of the surface's (`offset_deviations`; distance 0 for the approximation alone), or
    MAX_GRID cells a direction. Each step tries the grid finer in u, in v and in both, each by
    the factor the error's third-order decay predicts ((deviation / target)^(1/3), between 1.25
    and 2; knot lines kept as grid lines, `_finer_count`), and goes on from the one with fewest
    triangles that meets the target, else from the one that lowers the deviation most per triangle
    added (the surface decides which direction holds the error: a torus's tube needs fewer
    cells than its length round the axis, though it curves more). It stops where a step
    leaves the deviation above STALL_RATIO of what it was: the error is then not one that
    finer cells remove (a pole fitted open: 1.0 on Blender's sphere at every grid), and the
    offsets measured against the tolerance are flagged instead."""
    spans = [_spans(knots, degree) for knots, degree in zip(surface.knots, surface.degree)]
    target = REFINE_SHARE * tolerance

    measured = {}   # a grid one step tried and a later one tries again: measured once

    def attempt(grid):
        if grid not in measured:
            measured[grid] = _attempt(grid)
        return measured[grid]

    def _attempt(grid):
        space = CrissCrossSpline(grid, surface.domain)
        coefficients = fit_surface(surface, space, conditions)
        deviations = offset_deviations(surface, space, coefficients, distance)
        return space, coefficients, float(deviations.max()), deviations
    best = attempt(default_grid(surface))
    while best[2] > target:
        space, _, deviation, _ = best
        factor = float(np.clip((deviation / target) ** (1 / 3), 1.25, 2.0))
        finer_u = _finer_count(space.m, factor, spans[0])
        finer_v = _finer_count(space.n, factor, spans[1])
        candidates = {(finer_u, space.n), (space.m, finer_v), (finer_u, finer_v)}
        candidates.discard((space.m, space.n))
        if not candidates:
            break
        # fewest triangles first: the first that meets the target is the one taken (the
        # finer ones are not measured); the others all, for their gains
        tried, met = [], None
        for grid in sorted(candidates, key=lambda g: (g[0] * g[1], g)):
            tried.append(attempt(grid))
            if tried[-1][2] <= target:
                met = tried[-1]
                break
        if met is not None:
            best = met
            break
        gain = [np.log(deviation / max(t[2], 1e-300))
                / np.log(t[0].triangle_count / space.triangle_count) for t in tried]
        finer = tried[int(np.argmax(gain))]
        if finer[2] > STALL_RATIO * deviation:
            break  # refining does not help (a pole left open, a singular point): stop here
        best = finer
    return best[0], best[1], best[3]


def approximate(surface: BSplineSurface, grid: tuple[int, int] | None = None,
                tolerance: float | None = None, distance: float | None = None,
                collapse_poles: bool = True) -> list[TriangularBezier]:
    """The least-squares C1 quadratic spline of `surface` (Bastl Eq. 41) on the criss-cross
    triangulation of a grid of its domain: 4 m n quadratic TriangularBezier patches in the
    triangle order (docs/methods/bastl.md, quadratic_spline.py), the surface's seams closed
    and, with collapse_poles, its poles kept collapsed (`edge_conditions`).

    The grid: `grid` (m, n) uniform when given (the manual override); else, with a tolerance
    (a length), refined adaptively (`adaptive_grid`) until the exact offset at `distance` of
    the spline is within the tolerance of the surface's (sampled, nearest points both ways; the
    approximation alone with distance None); else `default_grid`, uniform. One least-squares
    system for x, y, z at once. Each patch's meta: role 'approximation', triangle, cell (i,
    j), domain_triangle (its vertices in the surface's (u, v)), grid,
    grid_choice ('given', 'tolerance' or 'default'), degree 2, source, offset_deviation (its
    `offset_deviations` figure at `distance`, or 0) and spline_distance: the largest distance
    from the patch to the surface (`patch_distance_errors`; also as max_error, the patch's
    error as an approximation of the surface, for the readers of that key). With a tolerance,
    patches whose spline_distance exceeds it are flagged in meta['flags']. The exact offsets
    of the patches measure their own distance from the surface's offset
    (exact_offset.measure_pieces): spline_distance is not it.
    """
    _check_surface(surface)
    poles, seams = edge_conditions(surface)
    conditions = (poles if collapse_poles else {}, seams)
    offset_distance = 0.0 if distance is None else float(distance)
    if grid is not None or tolerance is None:
        space = CrissCrossSpline(default_grid(surface) if grid is None else grid,
                                 surface.domain)
        coefficients = fit_surface(surface, space, conditions)
        deviations = offset_deviations(surface, space, coefficients, offset_distance)
        choice = "default" if grid is None else "given"
    else:
        space, coefficients, deviations = adaptive_grid(surface, tolerance, offset_distance,
                                                        conditions)
        choice = "tolerance"
    patches = space.patches(coefficients, name=f"{surface.name}.quadratic",
                            meta={"role": "approximation", "source": [surface.name], "degree": 2,
                                  "grid": [space.m, space.n], "grid_choice": choice})
    errors = patch_distance_errors(surface, patches)
    for patch, error, deviation in zip(patches, errors, deviations):
        patch.meta["spline_distance"] = patch.meta["max_error"] = float(error)
        patch.meta["offset_deviation"] = float(deviation)
        if tolerance is not None and error > tolerance:
            patch.meta["flags"] = [f"tolerance not reached: approximation error {error:.3g} > "
                                   f"{tolerance:.3g} (use a finer grid)"]
    return patches


# ---------------------------------------------------------------- the spline as one surface

# Quadratic Bernstein polynomials in canonical order (i, j, k) = (2,0,0), (1,1,0), (0,2,0),
# (1,0,1), (0,1,1), (0,0,2) and their s, t derivatives (w = 1 - s - t): value, d/ds, d/dt.
def _quadratic_bernstein(s, t):
    w = 1.0 - s - t
    one, zero = np.ones_like(s), np.zeros_like(s)
    value = np.stack([s * s, 2 * s * t, t * t, 2 * s * w, 2 * t * w, w * w], axis=-1)
    d_s = np.stack([2 * s, 2 * t, zero, 2 * (w - s), -2 * t, -2 * w], axis=-1)
    d_t = np.stack([zero, 2 * s, 2 * t, -2 * s, 2 * (w - t), -2 * w], axis=-1)
    # second derivatives are constants: d_ss, d_st, d_tt
    d_ss = np.array([2.0, 0.0, 0.0, -4.0, 0.0, 2.0]) * one[..., None]
    d_st = np.array([0.0, 2.0, 0.0, -2.0, -2.0, 2.0]) * one[..., None]
    d_tt = np.array([0.0, 0.0, 2.0, 0.0, -4.0, 2.0]) * one[..., None]
    return value, d_s, d_t, d_ss, d_st, d_tt


class SplineSurface:
    """The C1 quadratic spline (its 4 m n triangles in the triangle order) as one surface on the
    rectangle domain: derivatives at any (u, v) from the triangle holding it (locate), its
    Bezier ordinates and the chain rule through the triangle's affine map (s, t) -> (u, v) =
    s T0 + t T1 + (1 - s - t) T2 (quadratic: second derivatives constant per triangle, higher
    ones zero). Enough of a surface for core.nearest (foot points, offset_points): the
    nearest points of the spline's exact offset, which the exact method's pieces make up
    (fitting.piece_distances)."""
    kind = "quadratic_spline"

    def __init__(self, triangles: Sequence[TriangularBezier], domain: Rectangle) -> None:
        """From `approximate`'s triangles (in the triangle order) on the rectangle `domain`."""
        grid = triangles[0].meta["grid"]
        space = CrissCrossSpline(grid, domain)
        if len(triangles) != space.triangle_count:
            raise ValueError(f"a {grid[0]} x {grid[1]} spline has {space.triangle_count} "
                             f"triangles, got {len(triangles)}")
        self._build(space, np.array([t.points for t in triangles], dtype=float),
                    triangles[0].name.rsplit(".", 1)[0])

    @classmethod
    def of_space(cls, space: CrissCrossSpline, coefficients: ArrayLike,
                 name: str = "spline") -> SplineSurface:
        """The spline of basis coefficients in `space`, without making its patches."""
        surface = cls.__new__(cls)
        surface._build(space, space.ordinates(coefficients), name)
        return surface

    def _build(self, space, ordinates, name):
        self.space = space
        self.ordinates = ordinates                                               # (T, 6, 3)
        self.points = self.ordinates.reshape(-1, 3)
        self.domain = ((space.u0, space.u1), (space.v0, space.v1))
        corners = space.triangles()                                              # (T, 3, 2)
        # d(s, t)/d(u, v): the inverse of the columns T0 - T2, T1 - T2
        self.jacobian = np.linalg.inv(np.stack([corners[:, 0] - corners[:, 2],
                                                corners[:, 1] - corners[:, 2]], axis=-1))
        self.name = name

    def locate(self, u: ArrayLike, v: ArrayLike) -> tuple[Indices, Values, Values]:
        return self.space.locate(u, v)

    def derivatives(self, u: ArrayLike, v: ArrayLike, order: int = 1,
                    grid: bool = False) -> Derivatives:
        """[k, l] = d^(k+l) / du^k dv^l for k + l <= order at the flat (u, v): (order + 1,
        order + 1, N, 3); on the grid u x v with grid=True: (order + 1, order + 1, nu, nv, 3)."""
        u, v = np.ravel(np.asarray(u, float)), np.ravel(np.asarray(v, float))
        if grid:
            uu, vv = np.meshgrid(u, v, indexing="ij")
            flat = self.derivatives(uu.ravel(), vv.ravel(), order)
            return flat.reshape(flat.shape[:2] + (len(u), len(v), 3))
        triangle, s, t = self.locate(u, v)
        b, b_s, b_t, b_ss, b_st, b_tt = _quadratic_bernstein(s, t)
        net = self.ordinates[triangle]                                           # (N, 6, 3)
        m = self.jacobian[triangle]            # m[:, 0] = (ds/du, ds/dv), m[:, 1] = (dt/du, dt/dv)
        out = np.zeros((order + 1, order + 1, len(u), 3))

        def apply(basis):
            return np.einsum("nb,nbc->nc", basis, net)
        out[0, 0] = apply(b)
        if order >= 1:
            d_s, d_t = apply(b_s), apply(b_t)
            out[1, 0] = m[:, 0, 0, None] * d_s + m[:, 1, 0, None] * d_t
            out[0, 1] = m[:, 0, 1, None] * d_s + m[:, 1, 1, None] * d_t
        if order >= 2:
            d_ss, d_st, d_tt = apply(b_ss), apply(b_st), apply(b_tt)
            for (k, ell), (a, c) in (((2, 0), (0, 0)), ((1, 1), (0, 1)), ((0, 2), (1, 1))):
                # d^2/dx_a dx_c = sum over (s, t) pairs of the chain rule with constant m
                sa, ta, sc, tc = m[:, 0, a], m[:, 1, a], m[:, 0, c], m[:, 1, c]
                out[k, ell] = ((sa * sc)[:, None] * d_ss + (sa * tc + ta * sc)[:, None] * d_st
                             + (ta * tc)[:, None] * d_tt)
        return out

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> Points:
        return self.derivatives(u, v, 0)[0, 0]

    def normals(self, u: ArrayLike, v: ArrayLike) -> tuple[Points, Mask, Derivatives]:
        """Unit normals S_u x S_v / |S_u x S_v|, the mask where undefined, and the
        derivatives (as BSplineSurface.normals: the limit normal on a collapsed edge, which
        the spline keeps collapsed where the surface has one, `approximate`)."""
        from ...splines.differential import inward_sides, unit_normals
        u, v = np.ravel(np.asarray(u, float)), np.ravel(np.asarray(v, float))
        ders = self.derivatives(u, v, 2)
        normals, degenerate = unit_normals(ders, inward=inward_sides(u, v, self.domain))
        return normals, degenerate, ders


# ---------------------------------------------------------------- distance errors

def patch_distance_errors(surface: BSplineSurface, patches: Sequence[TriangularBezier],
                          resolution: int = ERROR_RESOLUTION) -> Values:
    """Largest distance (model units) from each patch to the surface, over a barycentric grid
    of `resolution` steps per edge, each point projected onto the surface by
    nearest.distances starting from the point's own (u, v) (meta['domain_triangle']): an
    upper bound of the distance to the nearest surface point at each sample."""
    s, t = lattice_points(int(resolution))
    bary = np.column_stack([s, t, 1.0 - s - t])
    points = _lattice_points(patches, bary)
    guesses = np.einsum("lk,pkd->pld", bary,
                        np.array([p.meta["domain_triangle"] for p in patches], dtype=float))
    points, guesses = points.reshape(-1, 3), guesses.reshape(-1, 2)
    # one Newton step from each guess: upper bounds (offset_deviations), then to the end where
    # a point can be the largest of its patch
    bounds, feet = nearest.distances(surface, points, guesses, steps=1)
    return refined_where_it_matters(
        bounds, lambda index: nearest.distances(surface, points[index], feet[index])[0],
        rows=len(patches)).reshape(len(patches), -1).max(axis=1)


def _lattice_points(patches, bary):
    """(P, L, 3): every patch at the barycentric points; one product for patches of one
    degree (homogeneous control points, so rational patches too)."""
    degrees = {p.degree for p in patches}
    if len(degrees) != 1:
        return np.array([p.evaluate(bary[:, 0], bary[:, 1]) for p in patches])
    homogeneous = np.array([p.homogeneous() for p in patches])
    values = np.einsum("lm,pmd->pld", bernstein_values(degrees.pop(), bary[:, 0], bary[:, 1]),
                       homogeneous)
    return values[..., :-1] / values[..., -1:]


def bounding_box_diameter(surface: BSplineSurface, samples: int = 101) -> float:
    """Diagonal of the bounding box of the surface itself (a samples x samples grid of its
    points): the size the paper's relative errors are of (Examples 3-4; sqrt(19) for Example
    3's graph over [-1.5, 1.5]^2 with z in [-0.5, 0.5]). Not bspline.bounding_box_diagonal,
    the box of the control points: that one is the size relative tolerances scale with
    (DESIGN.md: 1e-3 of the control net's diagonal), defined for every entity without
    sampling, and bounds this one from above (a B-spline lies in its control points' convex
    hull). They are equal where the net's extreme points lie on the surface (Blender's sphere,
    torus) and differ where the net overshoots (Example 3: 4.3649 against 4.3589, 0.14 %,
    which would bias the paper's 2.1 %)."""
    (u0, u1), (v0, v1) = surface.domain
    points = surface.evaluate(np.linspace(u0, u1, samples), np.linspace(v0, v1, samples),
                              grid=True).reshape(-1, 3)
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def relative_distance_error(surface: BSplineSurface, patches: Sequence[TriangularBezier],
                            resolution: int = ERROR_RESOLUTION) -> float:
    """Max distance from the spline surface to `surface` as a fraction of the diameter of the
    surface's bounding box (the figure of Bastl Examples 3-4)."""
    errors = patch_distance_errors(surface, patches, resolution)
    return float(errors.max()) / bounding_box_diameter(surface)


# ---------------------------------------------------------------- the paper's Example 3

def cosine_graph(u: ArrayLike, v: ArrayLike) -> Values:
    """Bastl Eq. (42): f(u, v) = 1/2 cos(4/5 u pi) cos(3/5 v pi)."""
    return 0.5 * np.cos(0.8 * np.pi * u) * np.cos(0.6 * np.pi * v)


def example3_surface(spans: int = 24, half_width: float = 1.5) -> BSplineSurface:
    """The graph of Eq. (42) over [-1.5, 1.5]^2 (Bastl Example 3; the paper does not state the
    domain) as a bicubic B-spline interpolating it at the Greville points of uniform knots with
    `spans` spans per direction (error 4e-6 of the bounding-box diameter at 24 spans: far below
    the quadratic spline's)."""
    from ...splines import basis
    inner = np.linspace(-half_width, half_width, spans + 1)
    knots = np.r_[[-half_width] * 3, inner, [half_width] * 3]
    nodes = basis.greville(knots, 3)
    collocation = basis.basis_matrix(knots, 3, nodes)[0]
    values = cosine_graph(nodes[:, None], nodes[None, :])
    z = np.linalg.solve(collocation, np.linalg.solve(collocation, values).T).T
    x, y = np.meshgrid(nodes, nodes, indexing="ij")  # cubic splines reproduce u and v exactly
    points = np.stack([x, y, z], axis=-1)
    return BSplineSurface((3, 3), (knots, knots), points, name="example3")
