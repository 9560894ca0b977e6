"""Mesh builders: pure numpy, right-handed, +Y up, counter-clockwise front faces.

Every builder returns a :class:`Mesh` with unit outward normals and UVs. They rest on two
constructions: a *grid* of points (heightfields, surfaces of revolution, swept profiles) and
flat *polygons* (prisms, boxes, roofs). :func:`merge` places meshes with affine matrices and
joins them, so a composite object (a house, a tree, a gondola) is one mesh per material.

UVs of flat faces and sweeps are in metres, so a texture tiles at the same world scale on
every face; the material decides how many metres one texture repeat covers.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

import numpy as np

from foveate.geometry.rotation import quat_from_axis_angle, quat_to_matrix
from foveate.scene.chunked import grid_chunks
from foveate.scene.model import Chunks, Mesh

HeightFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]
MeshPart = Mesh | tuple[Mesh, np.ndarray]

_UP = np.array([0.0, 1.0, 0.0])


# ---------------------------------------------------------------------------- placement


def placement(
    position: np.ndarray | Sequence[float],
    heading_deg: np.ndarray | float = 0.0,
    scale: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Affine matrices that scale, turn by a heading about +Y, then translate.

    The heading follows ``foveate.geometry.quat_from_yaw_pitch``: 0 keeps the local -Z axis
    (an object's front) facing world -Z, positive turns it to the right (clockwise seen from
    above). Arguments broadcast: ``position`` is (..., 3), ``heading_deg`` (...), ``scale``
    (..., 3) or anything broadcastable to it; the result is (..., 4, 4).
    """
    position = np.asarray(position, dtype=np.float64)
    heading = np.radians(np.asarray(heading_deg, dtype=np.float64))
    scale = np.asarray(scale, dtype=np.float64)
    if scale.ndim == 0:
        scale = np.full(3, float(scale))
    shape = np.broadcast_shapes(position.shape[:-1], heading.shape, scale.shape[:-1])
    position = np.broadcast_to(position, (*shape, 3))
    scale = np.broadcast_to(scale, (*shape, 3))
    cos, sin = np.broadcast_to(np.cos(heading), shape), np.broadcast_to(np.sin(heading), shape)
    m = np.zeros((*shape, 4, 4))
    m[..., 0, 0] = cos * scale[..., 0]
    m[..., 0, 2] = -sin * scale[..., 2]
    m[..., 1, 1] = scale[..., 1]
    m[..., 2, 0] = sin * scale[..., 0]
    m[..., 2, 2] = cos * scale[..., 2]
    m[..., :3, 3] = position
    m[..., 3, 3] = 1.0
    return m


def rotation(axis: Sequence[float], degrees: float) -> np.ndarray:
    """A 4x4 rotation counter-clockwise about ``axis`` (right-hand rule)."""
    m = np.eye(4)
    m[:3, :3] = quat_to_matrix(quat_from_axis_angle(np.asarray(axis, float), np.radians(degrees)))
    return m


def translation(offset: Sequence[float]) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = offset
    return m


# ------------------------------------------------------------------------------ merging


def merge(parts: Iterable[MeshPart], name: str = "mesh") -> Mesh:
    """One mesh from meshes, each optionally placed by a 4x4 affine matrix.

    Normals go through the inverse transpose, so non-uniform scales keep them perpendicular
    to their faces; a mirroring matrix also flips the winding, so front faces stay CCW.
    UVs are kept when every part has them.
    """
    positions, normals, uvs, indices = [], [], [], []
    base = 0
    for part in parts:
        mesh, matrix = (part, np.eye(4)) if isinstance(part, Mesh) else part
        linear, offset = matrix[:3, :3], matrix[:3, 3]
        normal_matrix = np.linalg.inv(linear).T
        normal = mesh.normals @ normal_matrix.T
        triangles = mesh.indices.reshape(-1, 3)
        if np.linalg.det(linear) < 0:
            triangles = triangles[:, ::-1]
        positions.append(mesh.positions @ linear.T + offset)
        normals.append(normal / np.linalg.norm(normal, axis=1, keepdims=True))
        uvs.append(mesh.uvs)
        indices.append(triangles + base)
        base += len(mesh.positions)
    if not positions:
        raise ValueError(f"merge {name!r}: no parts")
    has_uvs = all(uv is not None for uv in uvs)
    return Mesh(
        np.concatenate(positions),
        np.concatenate(normals),
        np.concatenate(indices),
        np.concatenate(uvs) if has_uvs else None,
        name=name,
    )


# ------------------------------------------------------------------------- grid surfaces


def _grid(
    points: np.ndarray, uvs: np.ndarray, normals: np.ndarray | None = None, name: str = "grid"
) -> Mesh:
    """Triangles over an (R, C) grid of points; faces point along d(column) x d(row).

    Without ``normals``, each vertex gets the area-weighted normal of its faces, so the
    grid is smooth inside and meets other grids at hard edges. Zero-area triangles (a cone's
    apex, a sphere's poles, a sweep tapered to a point) and the vertices only they used are
    dropped.
    """
    rows, cols = points.shape[:2]
    positions = points.reshape(-1, 3).astype(np.float64)
    index = np.arange(rows * cols).reshape(rows, cols)
    a, b = index[:-1, :-1], index[:-1, 1:]
    c, d = index[1:, 1:], index[1:, :-1]
    triangles = np.stack([np.stack([a, b, c], -1), np.stack([a, c, d], -1)], axis=2).reshape(-1, 3)
    corners = positions[triangles]
    face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    extent = np.ptp(positions, axis=0).max()
    keep = np.linalg.norm(face, axis=1) > 1e-9 * extent * extent
    triangles, face = triangles[keep], face[keep]
    if normals is None:
        accumulated = np.zeros_like(positions)
        for corner in range(3):
            np.add.at(accumulated, triangles[:, corner], face)
        vertex_normals = accumulated
    else:
        vertex_normals = normals.reshape(-1, 3).astype(np.float64)
    used = np.unique(triangles)
    remap = np.zeros(len(positions), dtype=np.int64)
    remap[used] = np.arange(len(used))
    vertex_normals = vertex_normals[used]
    return Mesh(
        positions[used],
        vertex_normals / np.linalg.norm(vertex_normals, axis=1, keepdims=True),
        remap[triangles],
        uvs.reshape(-1, 2)[used],
        name=name,
    )


def heightfield(
    height: HeightFunction, xs: np.ndarray, zs: np.ndarray, name: str = "heightfield"
) -> Mesh:
    """The surface y = height(x, z) sampled at a grid of (Nz, Nx) points, facing up.

    ``xs`` and ``zs`` are laid out like ``np.meshgrid(x, z)``: rows advance along +z,
    columns along +x. The grid may be warped (e.g. denser near a river) as long as it stays
    a grid. UVs are the (x, z) coordinates in metres.
    """
    return _grid(*_heightfield_points(height, xs, zs), name=name)


def chunked_heightfield(
    height: HeightFunction,
    xs: np.ndarray,
    zs: np.ndarray,
    name: str = "heightfield",
    *,
    chunk_cells: int = 11,
    levels: int = 3,
    error_pixels: float = 1.0,
) -> tuple[Mesh, Chunks]:
    """:func:`heightfield`, with its triangles in chunks that have levels of detail.

    The mesh has the same triangles, ordered chunk after chunk; see
    :func:`foveate.scene.chunked.grid_chunks` for the chunks and their arguments.
    """
    points, uvs = _heightfield_points(height, xs, zs)
    full = _grid(points, uvs, name=name)
    if len(full.positions) != points.shape[0] * points.shape[1]:
        raise ValueError(f"heightfield {name!r} has degenerate cells: it cannot be chunked")
    indices, chunks = grid_chunks(points, chunk_cells, levels, error_pixels)
    return Mesh(full.positions, full.normals, indices, full.uvs, name=name), chunks


def _heightfield_points(
    height: HeightFunction, xs: np.ndarray, zs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    xs, zs = np.asarray(xs, dtype=np.float64), np.asarray(zs, dtype=np.float64)
    points = np.stack([xs, height(xs, zs), zs], axis=-1).transpose(1, 0, 2)
    return points, points[..., [0, 2]]


def lathe(strips: Sequence[np.ndarray], sides: int, name: str = "lathe") -> Mesh:
    """A surface of revolution about +Y with ``sides`` facets around.

    Each strip is a (P, 4) array of profile points ``(radius, y, normal_radius, normal_y)``
    traversed with the outside on its right (upwards along a wall, outwards under a floor,
    inwards over a roof). Normals are smooth around the axis and within a strip; strips
    meet at hard edges. UVs: u goes once around, v is the arc length along the profile.
    """
    angles = np.linspace(0.0, 2.0 * np.pi, sides + 1)
    cos, sin = np.cos(angles), -np.sin(angles)
    meshes = []
    for strip in strips:
        radius, y, normal_r, normal_y = np.asarray(strip, dtype=np.float64).T
        points = np.stack(
            [radius[:, None] * cos, np.broadcast_to(y[:, None], (len(y), sides + 1)),
             radius[:, None] * sin], axis=-1)
        normals = np.stack(
            [normal_r[:, None] * cos, np.broadcast_to(normal_y[:, None], (len(y), sides + 1)),
             normal_r[:, None] * sin], axis=-1)
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(radius), np.diff(y)))])
        uvs = np.stack(np.broadcast_arrays(angles[None, :] / (2 * np.pi), arc[:, None]), -1)
        meshes.append(_grid(points, uvs, normals, name))
    return merge(meshes, name)


def sweep(
    path: np.ndarray,
    profile: np.ndarray,
    scales: np.ndarray | float = 1.0,
    closed: bool = False,
    name: str = "sweep",
) -> Mesh:
    """A 2D profile swept along a 3D path (a river, a path, a railing, a hull).

    At each path point the profile's (a, b) coordinates run along the horizontal ``side``
    (up x tangent) and the local up (tangent x side), scaled by ``scales``. Traverse the
    profile with the outside on its right, as in :func:`lathe` (a ribbon facing up goes
    from +a to -a; a closed profile goes counter-clockwise). Each profile segment is its own
    strip, smooth along the path and hard-edged against its neighbours. UVs: u is the arc
    length along the profile, v along the path, in metres.
    """
    path = np.asarray(path, dtype=np.float64)
    profile = np.asarray(profile, dtype=np.float64)
    if closed:
        profile = np.vstack([profile, profile[:1]])
    scales = np.broadcast_to(np.asarray(scales, dtype=np.float64), (len(path),))
    tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    side = np.cross(_UP, tangent)
    side /= np.linalg.norm(side, axis=1, keepdims=True)
    up = np.cross(tangent, side)
    offsets = profile[None, :, :1] * side[:, None] + profile[None, :, 1:] * up[:, None]
    points = path[:, None] + scales[:, None, None] * offsets
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    across = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(profile, axis=0), axis=1))])
    uvs = np.stack(np.broadcast_arrays(across[None, :] * scales[:, None], along[:, None]), axis=-1)
    segments = range(len(profile) - 1)
    return merge([_grid(points[:, k:k + 2], uvs[:, k:k + 2], name=name) for k in segments], name)


def ribbon(path: np.ndarray, width: np.ndarray | float, name: str = "ribbon") -> Mesh:
    """A flat strip of ``width`` along a polyline, facing up (a water surface, a path)."""
    return sweep(path, np.array([[0.5, 0.0], [-0.5, 0.0]]), scales=width, name=name)


def cone(
    radius: float,
    height: float,
    sides: int,
    top_radius: float = 0.0,
    caps: bool = True,
    name: str = "cone",
) -> Mesh:
    """A cone or truncated cone standing on y = 0, with its axis along +Y."""
    slope = np.array([height, radius - top_radius]) / np.hypot(height, radius - top_radius)
    strips = [np.array([[radius, 0.0, *slope], [top_radius, height, *slope]])]
    if caps:
        strips.insert(0, np.array([[0.0, 0.0, 0.0, -1.0], [radius, 0.0, 0.0, -1.0]]))
        if top_radius > 0.0:
            strips.append(np.array([[top_radius, height, 0.0, 1.0], [0.0, height, 0.0, 1.0]]))
    return lathe(strips, sides, name)


def cylinder(
    radius: float, height: float, sides: int, caps: bool = True, name: str = "cylinder"
) -> Mesh:
    """A cylinder (an n-sided smooth prism) standing on y = 0, axis along +Y."""
    return cone(radius, height, sides, top_radius=radius, caps=caps, name=name)


def sphere(radius: float, sides: int, rings: int, name: str = "sphere") -> Mesh:
    """A UV sphere centred on the origin, ``rings`` bands from pole to pole."""
    polar = np.linspace(0.0, np.pi, rings + 1)
    normal_r, normal_y = np.sin(polar), -np.cos(polar)
    strip = np.stack([radius * normal_r, radius * normal_y, normal_r, normal_y], axis=1)
    return lathe([strip], sides, name)


# ------------------------------------------------------------------------- flat polygons


def _polygons(polygons: Sequence[np.ndarray], name: str) -> Mesh:
    """Flat-shaded planar polygons, each counter-clockwise seen from its front.

    Each polygon is fanned from its first vertex, so it must be star-shaped from there
    (every convex polygon is). UVs project each face on its own plane, v pointing up the
    face where it is not horizontal.
    """
    positions, normals, uvs, indices = [], [], [], []
    base = 0
    for polygon in polygons:
        polygon = np.asarray(polygon, dtype=np.float64)
        # Newell's normal is exact for any planar polygon, convex or not.
        normal = np.cross(polygon, np.roll(polygon, -1, axis=0)).sum(axis=0)
        normal /= np.linalg.norm(normal)
        u_axis = np.cross(_UP, normal) if abs(normal[1]) < 0.999 else np.array([1.0, 0.0, 0.0])
        u_axis /= np.linalg.norm(u_axis)
        v_axis = np.cross(normal, u_axis)
        count = len(polygon)
        positions.append(polygon)
        normals.append(np.broadcast_to(normal, polygon.shape))
        uvs.append(np.stack([polygon @ u_axis, polygon @ v_axis], axis=1))
        fan = np.arange(1, count - 1)
        indices.append(base + np.stack([np.zeros_like(fan), fan, fan + 1], axis=1))
        base += count
    return Mesh(
        np.concatenate(positions), np.concatenate(normals), np.concatenate(indices),
        np.concatenate(uvs), name=name,
    )


def extrude(profile: np.ndarray, depth: float, name: str = "prism") -> Mesh:
    """A flat-shaded prism: an XY profile extruded along Z from -depth/2 to +depth/2.

    The profile is counter-clockwise seen from +Z and star-shaped from its first vertex.
    """
    profile = np.asarray(profile, dtype=np.float64)
    front = np.column_stack([profile, np.full(len(profile), 0.5 * depth)])
    back = np.column_stack([profile, np.full(len(profile), -0.5 * depth)])
    following = np.roll(np.arange(len(profile)), -1)
    sides = [np.array([front[i], back[i], back[j], front[j]]) for i, j in enumerate(following)]
    # The back face runs the other way round but keeps the first vertex, the fan's centre.
    back_face = np.concatenate([back[:1], back[:0:-1]])
    return _polygons([front, back_face, *sides], name)


def box(size: Sequence[float], name: str = "box") -> Mesh:
    """An axis-aligned box of ``(sx, sy, sz)`` centred on the origin."""
    sx, sy, sz = 0.5 * np.asarray(size, dtype=np.float64)
    return extrude(np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]), 2 * sz, name)


def gable_house(
    width: float, height: float, rise: float, depth: float, base: float = 0.0,
    name: str = "house",
) -> Mesh:
    """A house body: walls from y = ``base`` to ``height``, gable ends facing ±Z up to the ridge."""
    w = 0.5 * width
    profile = np.array([[0.0, height + rise], [-w, height], [-w, base], [w, base], [w, height]])
    return extrude(profile, depth, name)


def gable_roof(
    width: float, rise: float, depth: float, thickness: float, overhang: float,
    name: str = "roof",
) -> Mesh:
    """A pitched roof slab whose underside rests on walls ``width`` apart at y = 0.

    The ridge runs along Z at height ``rise``; eaves and gables overhang by ``overhang``.
    """
    w = 0.5 * width + overhang
    eave = -overhang * rise / (0.5 * width)
    # Listed from the inner apex, from which this chevron is star-shaped.
    profile = np.array([
        [0.0, rise], [w, eave], [w, eave + thickness], [0.0, rise + thickness],
        [-w, eave + thickness], [-w, eave],
    ])
    return extrude(profile, depth + 2 * overhang, name)
