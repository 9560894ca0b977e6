"""Levels of detail for a heightfield grid, in chunks that never crack where they meet.

The grid's cells are split into rectangular chunks: the renderer's cull units, each drawn
at its own level of detail. Level k merges a chunk's cells into blocks about 2^k cells
on a side:

- a block inside the chunk is two triangles between its corners;
- a block on the chunk's border is a fan from a grid point inside it over every grid
  point of its border sides (and the corners of its inner sides).

So every level of a chunk keeps the chunk's border at full resolution, and two chunks
meet along the same edges whatever levels they are drawn at: no cracks, no skirts.

Each level records its geometric error: the largest vertical distance between a grid
point and the coarse surface over it. The renderer draws the coarsest level whose error
projects to at most ``Chunks.error_pixels`` pixels of the view.
"""

from __future__ import annotations

import numpy as np

from foveate.scene.model import Chunks


def grid_chunks(
    points: np.ndarray,
    chunk_cells: int = 11,
    levels: int = 3,
    error_pixels: float = 1.0,
) -> tuple[np.ndarray, Chunks]:
    """Chunks with ``levels`` levels of detail over an (R + 1, C + 1, 3) grid of points.

    Points are addressed ``r * (C + 1) + c``, and every triangle winds like the full
    grid's (a, b, c), (a, c, d) split of cell (r, c) with a = (r, c), b = (r, c + 1),
    c = (r + 1, c + 1), d = (r + 1, c). Returns the full-resolution triangles chunk after
    chunk (the mesh's indices) and the chunks, whose level 0 is those same triangles.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 3 or min(points.shape[:2]) < 2:
        raise ValueError(
            f"a grid needs (R + 1, C + 1, 3) points with R, C >= 1, got {points.shape}"
        )
    if chunk_cells < 4:
        raise ValueError(f"chunks need at least 4 cells a side, got {chunk_cells}")
    if levels < 1:
        raise ValueError(f"need at least one level of detail, got {levels}")
    rows, cols = points.shape[0] - 1, points.shape[1] - 1
    row_edges = _split(0, rows, chunk_cells)
    col_edges = _split(0, cols, chunk_cells)
    # Every chunk must split into blocks of at least two cells, each with a grid point
    # strictly inside for a border block's fan.
    levels = levels if min(np.diff(row_edges).min(), np.diff(col_edges).min()) >= 4 else 1
    chunk_boxes = [
        (r0, r1, c0, c1)
        for r0, r1 in zip(row_edges[:-1], row_edges[1:], strict=True)
        for c0, c1 in zip(col_edges[:-1], col_edges[1:], strict=True)
    ]
    heights = points[..., 1]
    level_indices, first, count, error = [], [], [], []
    for level in range(levels):
        triangles, sizes, errors = [], [], []
        for box in chunk_boxes:
            chunk = _chunk_triangles(box, 2**level)
            triangles.append(chunk)
            sizes.append(len(chunk))
            errors.append(_vertical_error(chunk, heights) if level else 0.0)
        corners = np.concatenate(triangles)
        level_indices.append((corners[..., 0] * (cols + 1) + corners[..., 1]).reshape(-1))
        sizes = np.asarray(sizes) * 3
        first.append(np.r_[0, np.cumsum(sizes)[:-1]])
        count.append(sizes)
        error.append(errors)
    flat = points.reshape(-1, 3)
    bounds = np.stack(
        [
            np.stack([flat[_chunk_points(box, cols)].min(axis=0) for box in chunk_boxes]),
            np.stack([flat[_chunk_points(box, cols)].max(axis=0) for box in chunk_boxes]),
        ]
    )
    # A coarser level never claims less error than a finer one: levels are picked by
    # counting how many are within tolerance.
    error = np.maximum.accumulate(np.asarray(error, dtype=np.float64), axis=0)
    chunks = Chunks(
        levels=tuple(level_indices),
        first=np.asarray(first),
        count=np.asarray(count),
        error=error,
        bounds=bounds,
        error_pixels=error_pixels,
    )
    return level_indices[0], chunks


def _split(start: int, stop: int, size: int) -> np.ndarray:
    """Edges that cut [start, stop) into parts as close to ``size`` as whole parts allow
    (never smaller than ``size`` unless the whole range is)."""
    parts = max(1, (stop - start) // size)
    return start + np.round(np.linspace(0, stop - start, parts + 1)).astype(int)


def _chunk_points(box: tuple[int, int, int, int], cols: int) -> np.ndarray:
    r0, r1, c0, c1 = box
    r, c = np.mgrid[r0 : r1 + 1, c0 : c1 + 1]
    return (r * (cols + 1) + c).reshape(-1)


def _chunk_triangles(box: tuple[int, int, int, int], stride: int) -> np.ndarray:
    """The (T, 3, 2) triangles, as (row, column) grid points, of a chunk at ``stride``."""
    r0, r1, c0, c1 = box
    if stride == 1:
        r, c = np.mgrid[r0:r1, c0:c1]
        a, b = np.stack([r, c], -1), np.stack([r, c + 1], -1)
        cc, d = np.stack([r + 1, c + 1], -1), np.stack([r + 1, c], -1)
        return np.stack([np.stack([a, b, cc], -2), np.stack([a, cc, d], -2)], axis=2).reshape(
            -1, 3, 2
        )
    triangles = []
    row_blocks, col_blocks = _split(r0, r1, stride), _split(c0, c1, stride)
    for ra, rb in zip(row_blocks[:-1], row_blocks[1:], strict=True):
        for ca, cb in zip(col_blocks[:-1], col_blocks[1:], strict=True):
            top, bottom, left, right = ra == r0, rb == r1, ca == c0, cb == c1
            if not (top or bottom or left or right):
                a, b, cc, d = (ra, ca), (ra, cb), (rb, cb), (rb, ca)
                triangles += [(a, b, cc), (a, cc, d)]
                continue
            # Clockwise in (row, column): along the top row, down the right column, back
            # along the bottom row and up the left column; every grid point on a border side.
            ring = (
                [(ra, c) for c in (range(ca, cb) if top else (ca,))]
                + [(r, cb) for r in (range(ra, rb) if right else (ra,))]
                + [(rb, c) for c in (range(cb, ca, -1) if bottom else (cb,))]
                + [(r, ca) for r in (range(rb, ra, -1) if left else (rb,))]
            )
            centre = (ra + (rb - ra) // 2, ca + (cb - ca) // 2)
            triangles += [(centre, p, q) for p, q in zip(ring, ring[1:] + ring[:1], strict=True)]
    triangles = np.asarray(triangles)
    # Wind like the full grid: its triangles have negative area in (row, column).
    edge1, edge2 = triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    area = edge1[:, 0] * edge2[:, 1] - edge1[:, 1] * edge2[:, 0]
    triangles[area > 0] = triangles[area > 0][:, [0, 2, 1]]
    return triangles


def _vertical_error(triangles: np.ndarray, heights: np.ndarray) -> float:
    """The largest vertical distance between a grid point under ``triangles`` and the
    surface they make, interpolating heights over (row, column)."""
    lo = triangles.min(axis=1)
    span = int((triangles.max(axis=1) - lo).max()) + 1
    offsets = np.stack(np.mgrid[0:span, 0:span], -1).reshape(-1, 2)
    grid_points = lo[:, None, :] + offsets[None]  # (T, P, 2)
    p0, p1, p2 = (triangles[:, i, None, :].astype(np.float64) for i in range(3))
    e1, e2, rel = p1 - p0, p2 - p0, grid_points - p0
    det = e1[..., 0] * e2[..., 1] - e1[..., 1] * e2[..., 0]
    u = (rel[..., 0] * e2[..., 1] - rel[..., 1] * e2[..., 0]) / det
    v = (e1[..., 0] * rel[..., 1] - e1[..., 1] * rel[..., 0]) / det
    inside = (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1 + 1e-9)
    inside &= np.all(grid_points < heights.shape, axis=-1)
    rows, cols = np.where(inside, grid_points[..., 0], 0), np.where(inside, grid_points[..., 1], 0)
    h = [heights[triangles[:, i, 0], triangles[:, i, 1]][:, None] for i in range(3)]
    surface = h[0] + u * (h[1] - h[0]) + v * (h[2] - h[0])
    return float(np.max(np.where(inside, np.abs(heights[rows, cols] - surface), 0.0)))
