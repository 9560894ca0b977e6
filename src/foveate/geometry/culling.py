"""Frustum planes and vectorized AABB culling."""

from __future__ import annotations

import numpy as np


def frustum_planes(view_projection: np.ndarray) -> np.ndarray:
    """The six planes (left, right, bottom, top, near, far) of a clip matrix, as (6, 4).

    Each row ``(a, b, c, d)`` is normalized so that ``a*x + b*y + c*z + d`` is the signed
    distance of a world point to the plane, positive inside (Gribb & Hartmann).
    """
    m = np.asarray(view_projection, dtype=np.float64)
    rows = [m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]]
    planes = np.stack(rows)
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def transform_aabbs(
    local_min: np.ndarray, local_max: np.ndarray, matrices: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World AABBs of local boxes placed by affine matrices, broadcasting over both.

    One box (3,) under K matrices (K, 4, 4) gives K boxes, as do K boxes (K, 3) under one
    matrix (1, 4, 4) or under K matrices.
    """
    centre = 0.5 * (np.asarray(local_min) + np.asarray(local_max))
    half = 0.5 * (np.asarray(local_max) - np.asarray(local_min))
    linear = matrices[..., :3, :3]
    world_centre = np.einsum("...ij,...j->...i", linear, centre) + matrices[..., :3, 3]
    world_half = np.einsum("...ij,...j->...i", np.abs(linear), half)
    return world_centre - world_half, world_centre + world_half


def box_centres_and_halves(
    box_min: np.ndarray, box_max: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Boxes (K, 3) as centres and half extents, the form the frustum tests take.

    Both are (3, K), one row per axis: the tests then work along contiguous rows, which
    for thousands of boxes is several times faster than reducing across (K, 6) results.
    """
    box_min = np.asarray(box_min, dtype=np.float64)
    box_max = np.asarray(box_max, dtype=np.float64)
    return (
        np.ascontiguousarray((0.5 * (box_min + box_max)).T),
        np.ascontiguousarray((0.5 * (box_max - box_min)).T),
    )


def boxes_in_frustum(planes: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Boolean mask (K,) of boxes (as ``box_centres_and_halves`` gives them) that are not
    entirely outside any plane.

    Conservative: a box straddling a frustum corner may be kept, never a visible one dropped.
    A box is outside a plane when even its corner furthest along the plane's normal is
    behind it: ``centre·n + half·|n| + d < 0`` (two matrix products for all boxes).
    """
    return _corners_in_front(planes, centre, half, furthest=True)


def boxes_inside_frustum(planes: np.ndarray, centre: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Boolean mask (K,) of boxes entirely inside every plane (their nearest corner too)."""
    return _corners_in_front(planes, centre, half, furthest=False)


def _corners_in_front(
    planes: np.ndarray, centre: np.ndarray, half: np.ndarray, furthest: bool
) -> np.ndarray:
    normals = planes[:, :3]
    distance = normals @ centre  # (planes, K)
    extent = np.abs(normals) @ half
    if furthest:
        distance += extent
    else:
        distance -= extent
    return np.all(distance >= -planes[:, 3:], axis=0)
