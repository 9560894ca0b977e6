"""Chunked levels of detail of heightfield grids: one surface, no cracks, honest errors."""

from collections import Counter

import numpy as np
import pytest

from foveate.scene import primitives as prim
from foveate.scene.chunked import grid_chunks
from foveate.scene.model import Batch, Chunks, Material


def _points(rows, cols, height=lambda x, z: 0.3 * np.sin(x) * np.cos(0.7 * z)):
    """An (rows + 1, cols + 1, 3) grid: x is the row, z the column, 1 m apart."""
    x, z = np.mgrid[0 : rows + 1, 0 : cols + 1].astype(float)
    return np.stack([x, height(x, z), z], axis=-1)


def _triangles(chunks, level, chunk):
    start = chunks.first[level, chunk]
    return chunks.levels[level][start : start + chunks.count[level, chunk]].reshape(-1, 3)


def _grid_coordinates(triangles, cols):
    return np.stack([triangles // (cols + 1), triangles % (cols + 1)], axis=-1)


def _boundary_edges(triangles):
    """Directed edges used once: a triangulation's boundary (interior edges cancel)."""
    edges = Counter()
    for a, b, c in triangles.tolist():
        for edge in ((a, b), (b, c), (c, a)):
            edges[edge] += 1
    return {e for e in edges if (e[1], e[0]) not in edges}


def test_level_zero_is_the_full_grid_in_chunk_order():
    height = lambda x, z: 0.1 * x + np.sin(z)  # noqa: E731
    xs, zs = np.meshgrid(np.linspace(0, 30, 31), np.linspace(0, 20, 23))
    full = prim.heightfield(height, xs, zs)
    mesh, chunks = prim.chunked_heightfield(height, xs, zs)
    assert np.array_equal(mesh.positions, full.positions)
    assert np.array_equal(mesh.normals, full.normals)

    def triangles(indices):  # each triangle, rotated to start at its smallest index
        t = indices.reshape(-1, 3)
        t = np.stack([np.roll(row, -int(np.argmin(row))) for row in t])
        return sorted(map(tuple, t.tolist()))

    assert triangles(mesh.indices) == triangles(full.indices)  # same winding, too
    assert np.array_equal(chunks.levels[0], mesh.indices)


@pytest.mark.parametrize("shape", [(30, 25), (44, 44), (12, 57)])
def test_every_level_covers_each_chunk_once_and_keeps_its_border_at_full_resolution(shape):
    rows, cols = shape
    indices, chunks = grid_chunks(_points(rows, cols), chunk_cells=11, levels=3)
    total = 0.0
    for chunk in range(chunks.chunk_count):
        full = _triangles(chunks, 0, chunk)
        for level in range(len(chunks.levels)):
            triangles = _triangles(chunks, level, chunk)
            corners = _grid_coordinates(triangles, cols).astype(float)
            e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
            area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            # Wound like the full grid (negative in row, column), none degenerate, and
            # together exactly the chunk's area: no holes, no overlaps.
            assert np.all(area < 0)
            assert -area.sum() / 2 == pytest.approx(-_area(full, cols))
            # The same boundary as the full chunk: neighbours meet at any levels.
            assert _boundary_edges(triangles) == _boundary_edges(full)
        total += -_area(full, cols)
    assert total == pytest.approx(rows * cols)
    triangles = [level.size // 3 for level in chunks.levels]
    assert triangles[0] == 2 * rows * cols and triangles == sorted(triangles, reverse=True)
    assert triangles[-1] < 0.5 * triangles[0]


def _area(triangles, cols):
    corners = _grid_coordinates(triangles, cols).astype(float)
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    return (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum() / 2


def test_errors_are_the_height_of_what_a_level_leaves_out():
    # Flat but for one grid point, 2 m up, inside the first chunk: levels that keep that
    # point are exact; one that drops it strays by its full height.
    def height(x, z):
        return np.where((x == 3) & (z == 5), 2.0, 0.0)

    _, chunks = grid_chunks(_points(22, 22, height), chunk_cells=11, levels=3)
    kept = [3 * 23 + 5 in _triangles(chunks, level, 0) for level in range(3)]
    assert kept[0]
    for level in range(1, 3):
        assert chunks.error[level, 0] == pytest.approx(0.0 if kept[level] else 2.0)
    assert not all(kept), "a coarser level drops the raised point"
    assert np.all(chunks.error[:, 1:] == 0.0)  # the other chunks are flat


def test_a_plane_is_exact_at_every_level():
    _, chunks = grid_chunks(_points(30, 30, lambda x, z: 0.2 * x - 0.1 * z), levels=3)
    assert np.allclose(chunks.error, 0.0)


def test_bumpy_ground_has_errors_that_grow_with_the_level():
    _, chunks = grid_chunks(_points(44, 44), levels=3)
    assert np.all(chunks.error[0] == 0) and np.all(chunks.error[1] > 0)
    assert np.all(chunks.error[2] >= chunks.error[1])


def test_bad_grids_and_chunks_are_rejected():
    with pytest.raises(ValueError, match="at least 4 cells"):
        grid_chunks(_points(10, 10), chunk_cells=3)
    with pytest.raises(ValueError, match=r"\(R \+ 1, C \+ 1, 3\)"):
        grid_chunks(np.zeros((5, 3)))
    _, chunks = grid_chunks(_points(22, 22), levels=3)
    shrinking = chunks.error.copy()
    shrinking[2] = shrinking[1] / 2
    with pytest.raises(ValueError, match="coarser level's error"):
        Chunks(chunks.levels, chunks.first, chunks.count, shrinking, chunks.bounds)
    with pytest.raises(ValueError, match="whole triangles"):
        Chunks(chunks.levels, chunks.first, chunks.count + 1, chunks.error, chunks.bounds)


def test_a_chunked_batch_is_a_single_instance_of_its_own_mesh():
    height = lambda x, z: 0.0 * x  # noqa: E731
    xs, zs = np.meshgrid(np.linspace(0, 20, 21), np.linspace(0, 20, 21))
    mesh, chunks = prim.chunked_heightfield(height, xs, zs)
    Batch(mesh, Material(), np.eye(4), chunks=chunks)
    with pytest.raises(ValueError, match="one instance"):
        Batch(mesh, Material(), np.stack([np.eye(4)] * 2), chunks=chunks)
    other, _ = prim.chunked_heightfield(height, xs[:12, :12], zs[:12, :12])
    with pytest.raises(ValueError, match="level 0 must be the mesh's triangles"):
        Batch(other, Material(), np.eye(4), chunks=chunks)
