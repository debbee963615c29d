"""Triangles of a quadratic spline that are proper rigid motions of one another (grouped by
the distances between their control points, the motion fitted by Kabsch and verified), and
their offset pieces moved instead of computed again, meta turned with them.
Paper: none (an exact symmetry of Bastl et al.'s construction). Notes: docs/methods/bastl.md.
"""
from collections.abc import Sequence

import numpy as np

from ...splines.triangular import TriangularBezier
from ...splines.types import ArrayLike, Matrix, Points
from .cones import _quadric_matrix
from .cover import Cover
from .exact_poles import OneParameterCover

MOTION_TOLERANCE = 1e-12    # largest control-point residual of an accepted motion, of the size
KEY_RESOLUTION = 1e-9       # distances between control points compared at this share of size


def congruent_groups(triangles: Sequence[TriangularBezier],
                     size: float) -> list[tuple[int, Matrix, Points] | None]:
    """For each triangle, (representative index, rotation (3, 3), translation (3,)) mapping
    the representative's control points onto its own, or None where it is computed itself
    (a representative, or a triangle with no verified motion). Non-rational quadratic
    triangles of one dimension 3 only; others are all None."""
    out = [None] * len(triangles)
    usable = [k for k, tri in enumerate(triangles)
              if tri.degree == 2 and not tri.rational and tri.points.shape == (6, 3)]
    if len(usable) < 2 or not size > 0:
        return out
    points = np.array([triangles[k].points for k in usable])                  # (n, 6, 3)
    i, j = np.triu_indices(6, 1)
    distances = np.linalg.norm(points[:, i] - points[:, j], axis=2)          # (n, 15)
    keys = np.round(distances / (KEY_RESOLUTION * size)).astype(np.int64)
    _, first, group = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    group = group.ravel()
    members = np.flatnonzero(first[group] != np.arange(len(usable)))
    if not len(members):
        return out
    reps = first[group[members]]
    rotation, translation, residual = _motions(points[reps], points[members])
    for m, r, rot, move, res in zip(members, reps, rotation, translation, residual):
        if res <= MOTION_TOLERANCE * size:
            out[usable[m]] = (usable[r], rot, move)
    return out


def _motions(source, target):
    """Proper rigid motions (R, t) with R source + t closest to target (Kabsch), for stacks
    (n, k, 3) of corresponding points; and each one's largest residual."""
    cs, ct = source.mean(axis=1, keepdims=True), target.mean(axis=1, keepdims=True)
    covariance = np.swapaxes(source - cs, 1, 2) @ (target - ct)               # (n, 3, 3)
    u, _, vt = np.linalg.svd(covariance)
    sign = np.sign(np.linalg.det(np.swapaxes(vt, 1, 2) @ np.swapaxes(u, 1, 2)))
    fix = np.ones((len(source), 3))
    fix[:, 2] = np.where(sign == 0, 1.0, sign)
    rotation = np.swapaxes(vt, 1, 2) @ (fix[:, :, None] * np.swapaxes(u, 1, 2))
    translation = ct[:, 0] - (rotation @ cs[:, 0, :, None])[..., 0]
    moved = source @ np.swapaxes(rotation, 1, 2) + translation[:, None]
    residual = np.linalg.norm(moved - target, axis=2).max(axis=1)
    return rotation, translation, residual


def moved_pieces(pieces: Sequence[TriangularBezier], rotation: ArrayLike, translation: ArrayLike,
                 name: str, representative: str) -> list[TriangularBezier]:
    """The offset pieces of a triangle congruent to `representative` (its pieces given):
    control points moved; weights, trims and base maps kept (parameters do not move); the
    3-D data of meta turned by the rotation (moved_meta); meta['congruent_to'] names the
    representative."""
    rotation = np.asarray(rotation, float)
    out = []
    for number, piece in enumerate(pieces):
        meta = moved_meta(piece.meta, rotation)
        meta["congruent_to"] = representative
        meta["seconds"] = 0.0
        out.append(TriangularBezier.canonical(
            piece.degree, piece.points @ rotation.T + translation, piece.weights,
            trim=piece.trim, name=name if len(pieces) == 1 else f"{name}.{number}",
            meta=meta))
    return out


def moved_meta(meta: dict, rotation: Matrix) -> dict:
    """A piece's meta with its directions turned by `rotation`: its cover's (Cover.rotated,
    OneParameterCover.rotated), the normal cones (38) (a quadric x^T Q x becomes
    Q' = R Q R^T, a plane l becomes R l). The rest is in parameters, or figures of the offset
    that a rigid motion keeps."""
    out = dict(meta)
    if meta.get("flags"):
        out["flags"] = list(meta["flags"])
    cover = meta.get("cover")
    if cover is not None:
        kind = OneParameterCover if cover["kind"] == OneParameterCover.kind else Cover
        out["cover"] = kind.from_meta(cover).rotated(rotation).to_meta()
    if meta.get("cones") is not None:
        out["cones"] = [None if cone is None else [cone[0], _moved_cone(cone, rotation)]
                        for cone in meta["cones"]]
    return out


def _moved_cone(cone, rotation):
    kind, coefficients = cone[0], np.asarray(cone[1], float)
    if kind == "plane":
        return (rotation @ coefficients).tolist()
    moved = rotation @ _quadric_matrix(coefficients) @ rotation.T
    return [moved[0, 0], moved[1, 1], moved[2, 2], 2 * moved[0, 1], 2 * moved[0, 2],
            2 * moved[1, 2]]
