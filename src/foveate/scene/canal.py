"""The procedural canal village of the gondola ride (SPEC §5), deterministic from a seed.

A river meanders along +Z across a square map of low hills and cuts the village in two.
Houses line both banks, a footbridge crosses, a dense forest fills one bank downstream, and
three jetties mark where the ride starts and its two destinations end. Besides the
:class:`Scene`, :func:`build_canal_village` returns the layout the game needs: terrain and
river queries, colliders, poses, routes and coins.

Conventions: metres, +Y up, the water surface at y = 0. Headings follow
``foveate.geometry.quat_from_yaw_pitch``: 0 faces -Z, positive turns right (clockwise seen
from above); every model faces its local -Z.
"""

from __future__ import annotations

import functools
import math
import zlib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from foveate.geometry.transforms import EyePose, look_at
from foveate.scene import primitives as prim
from foveate.scene.model import (
    Batch,
    Chunks,
    Environment,
    Material,
    Mesh,
    PointLight,
    Scene,
    Shading,
    Sun,
)

MAP_EXTENT = 200.0  # half the side of the square map
_SKIRT = 80.0  # terrain and water drawn beyond the map, so no view ends at the world's edge
UPSTREAM_JETTY_Z = -145.0  # the ride starts here
BRIDGE_Z = -75.0
FRIEND_JETTY_Z = 5.0
HOME_JETTY_Z = 165.0
FOREST_Z = (45.0, 150.0)
MOORING_FROM_EDGE = 3.7  # a moored gondola's centre, measured from the waterline outwards
COIN_HOVER = 1.0  # coins float this high over the water, where the gondola sweeps them up


def _rng(seed: int, stream: str) -> np.random.Generator:
    """An independent generator per part of the layout, so changing one keeps the others."""
    return np.random.default_rng([seed, zlib.crc32(stream.encode())])


def _smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _waves(x: np.ndarray, z: np.ndarray, waves: np.ndarray) -> np.ndarray:
    """Sum of plane waves; ``waves`` rows are (amplitude, kx, kz, phase)."""
    x, z = np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64)
    total = np.zeros(np.broadcast_shapes(x.shape, z.shape))
    for amplitude, kx, kz, phase in waves:
        total += amplitude * np.cos(kx * x + kz * z + phase)
    return total


def _heading_deg(dx: np.ndarray | float, dz: np.ndarray | float) -> np.ndarray:
    """The heading that turns an object's front (local -Z) towards direction (dx, dz)."""
    return np.degrees(np.arctan2(dx, -np.asarray(dz)))


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=np.float64)
    array.setflags(write=False)
    return array


# ------------------------------------------------------------------------ river, terrain


@dataclass(frozen=True, eq=False)
class River:
    """A meandering channel whose centreline is x = centre_x(z), flowing towards +Z.

    The offset of a point is its perpendicular distance from the centreline, measured on
    the tangent at the same z, positive on the east (+X) bank. It is exact on the water
    and close (within a few per cent) out to the houses, and it is the one definition the
    terrain, the layout and :meth:`is_water` all use.
    """

    meanders: np.ndarray  # (K, 3): amplitude (m), wavenumber (rad/m), phase (rad)
    extent: float = MAP_EXTENT
    half_width: float = 8.0  # centreline to waterline
    bank_height: float = 1.0  # bank top above the water, also the depth of the bed below it
    bank_slope: float = 3.0  # half the horizontal width of the bank between bed and top
    water_level: float = 0.0
    centreline: np.ndarray = field(init=False)  # (N, 3) on the water surface, every 2 m

    def __post_init__(self) -> None:
        object.__setattr__(self, "meanders", _read_only(self.meanders))
        z = np.linspace(-self.extent, self.extent, int(self.extent) + 1)
        line = np.stack([self.centre_x(z), np.full_like(z, self.water_level), z], axis=1)
        object.__setattr__(self, "centreline", _read_only(line))

    @property
    def width(self) -> float:
        return 2.0 * self.half_width

    def centre_x(self, z: np.ndarray) -> np.ndarray:
        a, k, phase = self.meanders.T
        return np.sum(a * np.sin(np.multiply.outer(z, k) + phase), axis=-1)

    def _stretch(self, z: np.ndarray) -> np.ndarray:
        """Horizontal (along x) metres per metre of perpendicular offset at z."""
        a, k, phase = self.meanders.T
        slope = np.sum(a * k * np.cos(np.multiply.outer(z, k) + phase), axis=-1)
        return np.sqrt(1.0 + slope * slope)

    def offset(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Signed offset from the centreline, positive on the east (+X) bank."""
        z = np.asarray(z, dtype=np.float64)
        return (np.asarray(x, dtype=np.float64) - self.centre_x(z)) / self._stretch(z)

    def distance(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Distance from the centreline (the unsigned offset)."""
        return np.abs(self.offset(x, z))

    def is_water(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        inside_map = (np.abs(x) <= self.extent) & (np.abs(z) <= self.extent)
        return (self.distance(x, z) < self.half_width) & inside_map

    def to_xz(self, z: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The point at ``offset`` from the centreline level with ``z``."""
        z = np.asarray(z, dtype=np.float64)
        x = self.centre_x(z) + np.asarray(offset) * self._stretch(z)
        return x, np.broadcast_to(z, np.shape(x)).copy()

    def heading_deg(self, z: np.ndarray | float) -> np.ndarray:
        """The downstream heading at z."""
        a, k, phase = self.meanders.T
        slope = np.sum(a * k * np.cos(np.multiply.outer(z, k) + phase), axis=-1)
        return _heading_deg(slope, 1.0)


@dataclass(frozen=True, eq=False)
class Terrain:
    """Low hills, flattened along the river into banks and a promenade, carved by the channel."""

    river: River
    hills: np.ndarray  # (K, 4) plane waves (amplitude, kx, kz, phase)
    flat_width: float = 17.0  # the bank top stays level out to this offset
    blend_width: float = 60.0  # over which the banks rise into the hills
    rim_height: float = 9.0  # hills rising towards the east and west map edges

    def __post_init__(self) -> None:
        object.__setattr__(self, "hills", _read_only(self.hills))

    def height_at(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Ground height at (x, z); vectorized over any broadcastable arrays."""
        x, z = np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64)
        river = self.river
        reach = river.distance(x, z)
        bank = river.bank_height
        w, slope = river.half_width, river.bank_slope
        # Bed at -bank, top at +bank, the waterline (y = 0) exactly at the half width.
        channel = bank * (2.0 * _smoothstep(w - slope, w + slope, reach) - 1.0)
        hills = bank + 0.5 * (np.sum(self.hills[:, 0]) + _waves(x, z, self.hills))
        hills = hills + self.rim_height * _smoothstep(0.55 * river.extent, river.extent, np.abs(x))
        rise = _smoothstep(self.flat_width, self.flat_width + self.blend_width, reach)
        return river.water_level + channel + rise * (hills - bank)


def _make_terrain(seed: int) -> Terrain:
    rng = _rng(seed, "terrain")
    wavelengths = rng.uniform([280.0, 150.0], [360.0, 190.0])
    meanders = np.column_stack(
        [
            rng.uniform([13.0, 2.0], [20.0, 5.0]),
            2.0 * np.pi / wavelengths,
            rng.uniform(0.0, 2.0 * np.pi, 2),
        ]
    )
    directions = rng.uniform(0.0, 2.0 * np.pi, 4)
    numbers = 2.0 * np.pi / rng.uniform(90.0, 210.0, 4)
    hills = np.column_stack(
        [
            rng.uniform(1.0, 2.5, 4),
            numbers * np.cos(directions),
            numbers * np.sin(directions),
            rng.uniform(0.0, 2.0 * np.pi, 4),
        ]
    )
    return Terrain(River(meanders), hills)


# ---------------------------------------------------------------------------- the layout


@dataclass(frozen=True)
class Pose:
    """Where something stands (its feet, or a hull's waterline) and which way it faces."""

    position: tuple[float, float, float]
    heading_deg: float

    @property
    def forward(self) -> np.ndarray:
        h = math.radians(self.heading_deg)
        return np.array([math.sin(h), 0.0, -math.cos(h)])

    def matrix(self) -> np.ndarray:
        """The instance matrix that puts a model (facing local -Z) at this pose."""
        return prim.placement(self.position, self.heading_deg)


@dataclass(frozen=True)
class BoxCollider:
    """A box turned about +Y by ``heading_deg``; ``half_extents`` are along its own axes."""

    centre: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    heading_deg: float
    kind: str

    def axes_xz(self) -> np.ndarray:
        """The box's own x and z axes in the ground plane, rows of a (2, 2) array of (x, z)."""
        h = math.radians(self.heading_deg)
        return np.array([[math.cos(h), math.sin(h)], [-math.sin(h), math.cos(h)]])

    def contains_xz(self, x: np.ndarray, z: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points are inside the box's footprint grown by ``margin``."""
        (ax, az), (bx, bz) = self.axes_xz()
        dx = np.asarray(x, dtype=np.float64) - self.centre[0]
        dz = np.asarray(z, dtype=np.float64) - self.centre[2]
        hx, _, hz = self.half_extents
        inside_x = np.abs(dx * ax + dz * az) <= hx + margin
        return inside_x & (np.abs(dx * bx + dz * bz) <= hz + margin)

    def corners_xz(self) -> np.ndarray:
        """The footprint's four corners, (4, 2) as (x, z)."""
        hx, _, hz = self.half_extents
        local = np.array([[-hx, -hz], [hx, -hz], [hx, hz], [-hx, hz]])
        return np.array([self.centre[0], self.centre[2]]) + local @ self.axes_xz()

    def overlaps_xz(self, other: BoxCollider, margin: float = 0.0) -> bool:
        """Whether the two footprints, each grown by ``margin``, overlap (separating axes)."""
        apart = math.dist(self.centre[::2], other.centre[::2])
        if (
            apart
            > math.hypot(*self.half_extents[::2])
            + math.hypot(*other.half_extents[::2])
            + 2 * margin
        ):
            return False
        mine, theirs = self.corners_xz(), other.corners_xz()
        for axis in np.vstack([self.axes_xz(), other.axes_xz()]):
            a, b = mine @ axis, theirs @ axis
            if a.max() + 2 * margin < b.min() or b.max() + 2 * margin < a.min():
                return False
        return True


@dataclass(frozen=True)
class CircleCollider:
    """An upright post or pile: a circle in x-z between two heights."""

    centre_xz: tuple[float, float]
    radius: float
    y_range: tuple[float, float]
    kind: str


@dataclass(frozen=True, eq=False)
class Region:
    """A polygonal area of the map, outline (N, 2) as (x, z)."""

    outline: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "outline", _read_only(self.outline))

    def contains(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Even-odd point-in-polygon test, vectorized over points."""
        x, z = np.asarray(x, dtype=np.float64), np.asarray(z, dtype=np.float64)
        inside = np.zeros(np.broadcast_shapes(x.shape, z.shape), dtype=bool)
        (x0, z0), edges = self.outline[-1], self.outline
        for x1, z1 in edges:
            crosses = (z0 > z) != (z1 > z)
            with np.errstate(divide="ignore", invalid="ignore"):
                cut = x0 + (z - z0) * (x1 - x0) / (z1 - z0)
            inside ^= crosses & (x < cut)
            x0, z0 = x1, z1
        return inside

    @property
    def area(self) -> float:
        x, z = self.outline.T
        return 0.5 * abs(float(np.dot(x, np.roll(z, -1)) - np.dot(z, np.roll(x, -1))))


@dataclass(frozen=True)
class Destination:
    """Where a ride can end: a marked jetty and the area around it."""

    name: str  # "friend" or "home"
    title: str  # for the story's message
    centre: tuple[float, float, float]  # of the marked area, on the jetty deck
    radius: float
    mooring: Pose  # the gondola's pose when docked, on the water
    landing: tuple[float, float, float]  # where the customer steps off, on the deck


@dataclass(frozen=True, eq=False)
class Route:
    """A gondola route on the water from the start mooring to a destination's mooring."""

    destination: str
    waypoints: np.ndarray  # (N, 3) on the water surface, about every 3 m
    coin_indices: np.ndarray  # into CanalVillage.coins, in the order the route meets them

    def __post_init__(self) -> None:
        object.__setattr__(self, "waypoints", _read_only(self.waypoints))
        indices = np.array(self.coin_indices, dtype=np.int64)
        indices.setflags(write=False)
        object.__setattr__(self, "coin_indices", indices)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Bridge:
    """The footbridge: an arched deck across the river on two piers standing in the water."""

    centre: tuple[float, float, float]  # on the river's centreline, at the deck's crown
    heading_deg: float  # the deck runs along this heading's right (local +X) axis
    span: float
    width: float
    clearance: float  # lowest underside above the water between the piers
    colliders: tuple[BoxCollider, ...]  # piers and deck segments, each with its heights


@dataclass(frozen=True)
class Viewpoint:
    name: str
    pose: EyePose


@dataclass(frozen=True, eq=False)
class CanalVillage:
    """The village scene and everything the game needs to know about its layout."""

    seed: int
    scene: Scene
    terrain: Terrain  # terrain.height_at(x, z)
    river: River  # river.is_water / distance / offset, river.centreline, river.width
    extent: float  # the map is [-extent, extent] in x and z
    houses: tuple[BoxCollider, ...]
    obstacles: tuple[BoxCollider | CircleCollider, ...]  # houses, jetties, piers, posts, poles
    tree_trunks: np.ndarray  # (N, 3) rows (x, z, radius): circle colliders for every tree
    bridge: Bridge
    gondola_start: Pose
    customer_start: Pose  # on the terrain, to the right of the start jetty seen from the gondola
    customer_walk: np.ndarray  # (N, 3) from the customer's start to the boarding point
    boarding_point: tuple[float, float, float]  # on the start jetty's deck, by the gondola
    friend: Pose  # the customer's friend, waiting on the terrain at the friend's jetty
    destinations: tuple[Destination, Destination]  # the friend's place, the customer's house
    routes: tuple[Route, Route]  # one per destination, same order
    coins: np.ndarray  # (M, 3) coin centres, hovering over the water along the routes
    forest: Region  # the dense forest
    sound_source: tuple[float, float, float]  # the river's sound, near its upstream end
    viewpoints: tuple[Viewpoint, ...]
    gondola_batches: tuple[int, ...]  # scene batches whose one instance is the gondola's pose
    customer_batches: tuple[int, ...]  # scene batches whose one instance is the customer's pose

    def __post_init__(self) -> None:
        object.__setattr__(self, "tree_trunks", _read_only(self.tree_trunks))
        object.__setattr__(self, "customer_walk", _read_only(self.customer_walk))
        object.__setattr__(self, "coins", _read_only(self.coins))

    def destination(self, name: str) -> Destination:
        return next(d for d in self.destinations if d.name == name)

    def route(self, destination: str) -> Route:
        return next(r for r in self.routes if r.destination == destination)

    def viewpoint(self, name: str) -> EyePose:
        for view in self.viewpoints:
            if view.name == name:
                return view.pose
        raise KeyError(f"no viewpoint {name!r}; have {[v.name for v in self.viewpoints]}")


# ------------------------------------------------------------------ textures, materials


def _value_noise(rng: np.random.Generator, size: int, cells: tuple[int, int]) -> np.ndarray:
    """Tileable smooth noise in [0, 1] of shape (size, size) with (rows, cols) lattice cells."""
    lattice = rng.random(cells)
    axes = []
    for count in cells:
        coordinate = np.arange(size) * count / size
        low = np.floor(coordinate).astype(int)
        frac = coordinate - low
        axes.append((low % count, (low + 1) % count, frac * frac * (3.0 - 2.0 * frac)))
    (r0, r1, fr), (c0, c1, fc) = axes
    top = lattice[np.ix_(r0, c0)] * (1 - fc) + lattice[np.ix_(r0, c1)] * fc
    bottom = lattice[np.ix_(r1, c0)] * (1 - fc) + lattice[np.ix_(r1, c1)] * fc
    return top * (1 - fr[:, None]) + bottom * fr[:, None]


def _fbm(
    rng: np.random.Generator, size: int, cells: tuple[int, int], octaves: int = 4
) -> np.ndarray:
    """Fractal noise in [0, 1]: octaves of value noise, each twice as fine and half as strong."""
    rows, cols = cells
    total = sum(
        0.5**o * _value_noise(rng, size, (rows * 2**o, cols * 2**o)) for o in range(octaves)
    )
    return (total - total.min()) / (np.ptp(total) + 1e-12)


def _rgba(rgb: np.ndarray) -> np.ndarray:
    """(H, W) luminance or (H, W, 3) colour in [0, 1] as an opaque RGBA uint8 image."""
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.ndim == 2:
        rgb = np.repeat(rgb[..., None], 3, axis=2)
    alpha = np.ones(rgb.shape[:2] + (1,))
    return np.round(255 * np.clip(np.concatenate([rgb, alpha], axis=2), 0, 1)).astype(np.uint8)


def _tile_texture(
    rng: np.random.Generator, size: int, rows: int, cols: int, groove: float, relief: str
) -> np.ndarray:
    """Luminance of a tiled surface: tiles of random shade split by dark grooves.

    ``relief`` shapes each tile: "round" (roof tiles, staggered, bulging across), "flat"
    (cobbles, staggered), "grain" (planks in straight columns, streaked along their length).
    """
    v, u = np.mgrid[0:size, 0:size] / size
    row_f = v * rows
    row = np.floor(row_f).astype(int)
    col_f = u * cols + (0.0 if relief == "grain" else 0.5 * (row % 2))
    col = np.floor(col_f).astype(int) % cols
    fv, fu = row_f - row, col_f - np.floor(col_f)
    shade = 0.78 + 0.22 * rng.random((rows, cols))[row, col]
    edge = np.minimum(np.minimum(fu, 1 - fu) * rows / cols, np.minimum(fv, 1 - fv))
    mortar = 0.55 + 0.45 * _smoothstep(0.0, groove, edge)
    if relief == "round":
        body = 0.8 + 0.2 * np.sin(np.pi * fu) * (0.7 + 0.3 * fv)
    elif relief == "grain":
        body = 0.85 + 0.15 * _fbm(rng, size, (24, 2))
    else:
        body = 0.88 + 0.12 * _fbm(rng, size, (8, 8), octaves=3)
    return shade * mortar * body


@functools.cache
def _textures() -> dict[str, np.ndarray]:
    """The village's procedural textures, the same for every seed (so they are built once)."""
    rng = np.random.default_rng(20120611)
    size = 128
    grass_mix = _fbm(rng, 256, (4, 4))[..., None]
    speckle = 0.85 + 0.15 * _fbm(rng, 256, (32, 32), octaves=2)[..., None]
    lush, dry = np.array([0.36, 0.56, 0.22]), np.array([0.58, 0.53, 0.32])
    grass = lush * (1 - grass_mix) + dry * grass_mix
    stripes = np.where(
        (np.arange(32) // 4 % 2 == 0)[:, None, None],
        np.array([0.95, 0.95, 0.92]),
        np.array([0.18, 0.22, 0.50]),
    )
    return {
        "grass": _rgba(grass * speckle),
        "plaster": _rgba(0.8 + 0.2 * _fbm(rng, size, (4, 4))),
        "roof": _rgba(_tile_texture(rng, size, rows=8, cols=6, groove=0.12, relief="round")),
        "planks": _rgba(_tile_texture(rng, size, rows=1, cols=6, groove=0.05, relief="grain")),
        "cobbles": _rgba(_tile_texture(rng, size, rows=8, cols=8, groove=0.15, relief="flat")),
        "bark": _rgba(0.7 + 0.3 * _fbm(rng, 64, (1, 8))),
        "foliage": _rgba(0.65 + 0.35 * _fbm(rng, 64, (4, 4))),
        "cloth": _rgba(0.9 + 0.1 * _fbm(rng, 64, (16, 16), octaves=2)),
        "stripes": _rgba(np.broadcast_to(stripes, (32, 32, 3))),
    }


@dataclass(frozen=True, eq=False)
class _Surface:
    """A material and how many metres of mesh UV one repeat of its texture covers."""

    material: Material
    repeat_m: float = 1.0


def _surface(
    name: str,
    color: Sequence[float],
    texture: str | None = None,
    repeat_m: float = 1.0,
    roughness: float = 0.8,
    metallic: float = 0.0,
    shading: Shading = Shading.STANDARD,
) -> _Surface:
    material = Material(
        base_color=(*color, 1.0),
        roughness=roughness,
        metallic=metallic,
        texture=None if texture is None else _textures()[texture],
        shading=shading,
        name=name,
    )
    return _Surface(material, repeat_m)


@dataclass(frozen=True, eq=False)
class _Palette:
    grass: _Surface
    water: _Surface
    cobbles: _Surface
    plaster: _Surface
    roof: _Surface
    glass: _Surface
    wood: _Surface
    stone: _Surface
    bark: _Surface
    foliage: _Surface
    iron: _Surface
    lamp: _Surface
    gold: _Surface
    lacquer: _Surface
    silver: _Surface
    cushion: _Surface
    cloth: _Surface
    stripes: _Surface
    skin: _Surface
    straw: _Surface


@functools.cache
def _palette() -> _Palette:
    """Every material of the village. Immutable, so all villages share them."""
    return _Palette(
        grass=_surface("grass", (1.0, 1.0, 1.0), "grass", repeat_m=7.0, roughness=0.95),
        water=_surface("water", (0.10, 0.26, 0.30), roughness=0.08, shading=Shading.WATER),
        cobbles=_surface("cobbles", (0.80, 0.74, 0.64), "cobbles", repeat_m=3.0),
        plaster=_surface("plaster", (1.0, 1.0, 1.0), "plaster", repeat_m=3.0, roughness=0.9),
        roof=_surface("roof tiles", (1.0, 1.0, 1.0), "roof", repeat_m=2.4, roughness=0.7),
        glass=_surface("window glass", (0.16, 0.20, 0.26), roughness=0.1),
        wood=_surface("wood", (0.58, 0.42, 0.28), "planks", repeat_m=2.0, roughness=0.75),
        stone=_surface("stone", (0.64, 0.62, 0.58), "cobbles", repeat_m=2.0, roughness=0.85),
        bark=_surface("bark", (0.40, 0.30, 0.22), "bark", repeat_m=1.5, roughness=0.95),
        foliage=_surface("foliage", (0.30, 0.50, 0.20), "foliage", repeat_m=1.5, roughness=0.9),
        iron=_surface("iron", (0.10, 0.10, 0.11), roughness=0.45, metallic=0.8),
        lamp=_surface("lantern glass", (1.0, 0.82, 0.50), shading=Shading.EMISSIVE),
        gold=_surface("gold", (1.0, 0.78, 0.26), roughness=0.3, metallic=0.55),
        lacquer=_surface("black lacquer", (0.03, 0.03, 0.035), roughness=0.18),
        silver=_surface("silver", (0.86, 0.86, 0.88), roughness=0.25, metallic=1.0),
        cushion=_surface("cushion", (0.62, 0.08, 0.10), "cloth", roughness=0.95),
        cloth=_surface("cloth", (1.0, 1.0, 1.0), "cloth", repeat_m=0.5, roughness=0.9),
        stripes=_surface("striped cloth", (1.0, 1.0, 1.0), "stripes", repeat_m=0.5),
        skin=_surface("skin", (0.88, 0.68, 0.55), roughness=0.7),
        straw=_surface("straw", (0.86, 0.76, 0.46), "planks", repeat_m=0.3, roughness=0.9),
    )


# ------------------------------------------------------------------------------- models

Parts = list[tuple[_Surface, prim.MeshPart]]


@dataclass(frozen=True, eq=False)
class _Model:
    """A composite object in its own frame: one merged mesh per surface."""

    meshes: tuple[tuple[_Surface, Mesh], ...]

    @classmethod
    def build(cls, name: str, parts: Iterable[tuple[_Surface, prim.MeshPart]]) -> _Model:
        groups: dict[_Surface, list[prim.MeshPart]] = {}
        for surface, part in parts:
            groups.setdefault(surface, []).append(part)
        meshes = []
        for surface, group in groups.items():
            mesh = prim.merge(group, f"{name}/{surface.material.name}")
            uvs = None if mesh.uvs is None else mesh.uvs / surface.repeat_m
            mesh = Mesh(mesh.positions, mesh.normals, mesh.indices, uvs, mesh.name)
            meshes.append((surface, mesh))
        return cls(tuple(meshes))

    def batches(
        self,
        matrices: np.ndarray,
        tints: Mapping[_Surface, np.ndarray] | None = None,
        casts_shadow: bool = True,
    ) -> list[Batch]:
        tints = tints or {}
        return [
            Batch(mesh, surface.material, matrices, tints.get(surface), casts_shadow, mesh.name)
            for surface, mesh in self.meshes
        ]


def _rod(
    start: Sequence[float], end: Sequence[float], radius: float, sides: int = 5
) -> prim.MeshPart:
    """A thin cylinder from one point to another (posts, oars, railings)."""
    start, end = np.asarray(start, dtype=np.float64), np.asarray(end, dtype=np.float64)
    along = end - start
    length = float(np.linalg.norm(along))
    direction = along / length
    axis = np.cross([0.0, 1.0, 0.0], direction)
    if np.linalg.norm(axis) < 1e-9:
        turn = np.eye(4) if direction[1] > 0 else prim.rotation((1.0, 0.0, 0.0), 180.0)
    else:
        turn = prim.rotation(axis, math.degrees(math.acos(np.clip(direction[1], -1.0, 1.0))))
    return prim.cylinder(radius, length, sides), prim.translation(start) @ turn


@dataclass(frozen=True)
class _HouseStyle:
    width: float  # along the front, which faces the river
    depth: float
    wall_height: float
    rise: float  # roof ridge above the wall tops
    ridge_along_front: bool  # eaves (not a gable) face the river


_HOUSE_STYLES = (
    _HouseStyle(6.0, 5.5, 3.2, 2.2, ridge_along_front=False),  # cottage
    _HouseStyle(6.5, 7.0, 6.0, 2.6, ridge_along_front=False),  # townhouse
    _HouseStyle(4.8, 5.2, 8.8, 2.4, ridge_along_front=False),  # narrow tall house
    _HouseStyle(10.0, 6.0, 4.6, 2.8, ridge_along_front=True),  # long house
    _HouseStyle(8.0, 8.0, 6.2, 3.0, ridge_along_front=True),  # merchant's house
)
_FOUNDATION = 1.5  # walls reach this far below the house's origin, into sloping ground
_MAX_HOUSE_SLOPE = 1.2  # metres of ground rise across a footprint; steeper plots stay empty
_STOREY = 2.9


def _house_parts(style: _HouseStyle, palette: _Palette) -> Parts:
    """Walls with gables, a tiled roof, a chimney, windows and a door facing -Z."""
    w, d, h = style.width, style.depth, style.wall_height
    # Build with the gables on ±Z, then turn a quarter if the ridge runs along the front.
    across, along = (d, w) if style.ridge_along_front else (w, d)
    turn = prim.rotation((0.0, 1.0, 0.0), 90.0) if style.ridge_along_front else np.eye(4)
    parts: Parts = [
        (palette.plaster, (prim.gable_house(across, h, style.rise, along, -_FOUNDATION), turn)),
        (
            palette.roof,
            (
                prim.gable_roof(across, style.rise, along, 0.22, 0.45),
                turn @ prim.translation((0.0, h, 0.0)),
            ),
        ),
        (
            palette.plaster,
            (
                prim.box((0.7, 2.0, 0.7)),
                prim.translation((0.25 * w, h + 0.5 * style.rise + 0.5, 0.2 * d)),
            ),
        ),
    ]
    pane, door = prim.box((0.85, 1.15, 0.1)), prim.box((1.1, 2.1, 0.12))
    # Each wall as (centre x, centre z, heading, length along the wall).
    walls = (
        (0.0, -0.5 * d, 0.0, w),
        (0.0, 0.5 * d, 180.0, w),
        (-0.5 * w, 0.0, -90.0, d),
        (0.5 * w, 0.0, 90.0, d),
    )
    storeys = max(1, int(h // _STOREY))
    for index, (cx, cz, heading, length) in enumerate(walls):
        columns = max(1, int(length // 2.3))
        along_wall = (np.arange(columns) + 0.5) * length / columns - 0.5 * length
        for storey in range(storeys):
            for t in along_wall:
                is_front_ground = index == 0 and storey == 0
                if is_front_ground and abs(t) < 1.2:
                    continue
                offset = prim.placement((0.0, storey * _STOREY + 1.5, 0.0), heading)
                parts.append((palette.glass, (pane, _wall_point(cx, cz, heading, t) @ offset)))
    parts.append((palette.wood, (door, prim.translation((0.0, 1.05, -0.5 * d)))))
    return parts


def _wall_point(cx: float, cz: float, heading: float, along: float) -> np.ndarray:
    """Translation to a point ``along`` a wall centred at (cx, cz) that faces ``heading``."""
    right = prim.placement((0.0, 0.0, 0.0), heading)[:3, 0]
    return prim.translation((cx + along * right[0], 0.0, cz + along * right[2]))


def _person_parts(clothes: _Surface, palette: _Palette) -> Parts:
    """A low-poly person 1.75 m tall, feet at the origin, facing -Z."""
    torso = prim.cone(0.24, 0.62, 7, top_radius=0.19)
    parts: Parts = [
        (clothes, (torso, prim.translation((0.0, 0.84, 0.0)) @ np.diag([1.0, 1.0, 0.62, 1.0]))),
        (palette.skin, (prim.sphere(0.12, 8, 6), prim.translation((0.0, 1.62, 0.0)))),
    ]
    for side in (-1.0, 1.0):
        parts += [
            (clothes, (prim.box((0.16, 0.86, 0.2)), prim.translation((0.1 * side, 0.43, 0.0)))),
            (
                clothes,
                (
                    prim.box((0.1, 0.62, 0.12)),
                    prim.translation((0.29 * side, 1.14, 0.0))
                    @ prim.rotation((0.0, 0.0, 1.0), 6.0 * side),
                ),
            ),
            (
                palette.skin,
                (prim.box((0.08, 0.1, 0.08)), prim.translation((0.33 * side, 0.78, 0.0))),
            ),
        ]
    return parts


def _gondola_parts(palette: _Palette) -> Parts:
    """An 11 m gondola, bow to -Z, waterline at y = 0, its gondolier standing at the stern."""
    half = 5.5
    along = np.linspace(half, -half, 25)
    u = along / half
    lift = np.where(u < 0, 0.95, 0.6) * np.abs(u) ** 3
    spine = np.stack([np.zeros_like(along), lift, along], axis=1)
    taper = np.sqrt(np.clip(1.0 - u * u, 0.0, 1.0)) ** 0.7
    section = np.array(
        [
            [0.0, -0.28],
            [0.42, -0.24],
            [0.66, -0.02],
            [0.72, 0.3],
            [-0.72, 0.3],
            [-0.66, -0.02],
            [-0.42, -0.24],
        ]
    )
    gondolier = prim.translation((0.0, 0.3, 3.7))
    hat = gondolier @ prim.translation((0.0, 1.72, 0.0))
    parts: Parts = [
        (palette.lacquer, prim.sweep(spine, section, taper, closed=True, name="hull")),
        (palette.silver, (prim.box((0.05, 0.7, 0.45)), prim.translation((0.0, 1.05, -5.25)))),
        (palette.cushion, (prim.box((0.9, 0.3, 1.0)), prim.translation((0.0, 0.42, 0.8)))),
        (palette.cushion, (prim.box((0.9, 0.5, 0.12)), prim.translation((0.0, 0.62, 1.3)))),
        (palette.wood, (prim.box((0.12, 0.5, 0.12)), prim.translation((0.62, 0.55, 3.3)))),
        (palette.wood, _rod((0.32, 1.1, 3.45), (1.25, -0.3, 0.4), 0.035)),
        (palette.straw, (prim.cylinder(0.23, 0.02, 10), hat)),
        (palette.straw, (prim.cylinder(0.13, 0.1, 10), hat)),
    ]
    parts += [
        (surface, _placed(part, gondolier))
        for surface, part in _person_parts(palette.stripes, palette)
    ]
    return parts


def _placed(part: prim.MeshPart, matrix: np.ndarray) -> prim.MeshPart:
    mesh, inner = (part, np.eye(4)) if isinstance(part, Mesh) else part
    return mesh, matrix @ inner


_TRUNK_RADIUS = {"conifer": 0.22, "broadleaf": 0.25, "poplar": 0.18}


def _tree_parts(species: str, palette: _Palette, coarse: bool = False) -> Parts:
    """One tree, base at the origin: "conifer", "broadleaf" or "poplar".

    ``coarse`` is the distant look: one low crown of the same size, a three-sided trunk.
    """
    if species == "conifer":
        tiers = (
            ((2.0, 7.4, 1.8),) if coarse else ((2.0, 4.0, 1.8), (1.6, 3.4, 3.6), (1.1, 2.8, 5.4))
        )
        crowns = [
            (prim.cone(radius, height, 4 if coarse else 7), prim.translation((0.0, y, 0.0)))
            for radius, height, y in tiers
        ]
        trunk_height = 2.6
    elif species == "broadleaf":
        crowns = (
            [(prim.sphere(2.3, 5, 3), prim.translation((0.3, 4.5, 0.2)))]
            if coarse
            else [
                (prim.sphere(2.1, 7, 4), prim.translation((0.0, 4.2, 0.0))),
                (prim.sphere(1.4, 5, 3), prim.translation((0.9, 5.4, 0.5))),
            ]
        )
        trunk_height = 3.2
    else:
        crowns = [
            (
                prim.sphere(1.0, 5 if coarse else 7, 3 if coarse else 6),
                prim.translation((0.0, 5.0, 0.0)) @ np.diag([1.0, 3.2, 1.0, 1.0]),
            )
        ]
        trunk_height = 2.4
    trunk = prim.cylinder(_TRUNK_RADIUS[species], trunk_height, 3 if coarse else 5, caps=False)
    return [(palette.bark, trunk), *[(palette.foliage, crown) for crown in crowns]]


# A tree spanning fewer pixels than this is drawn with its coarse model.
_TREE_LOD_PIXELS = 40.0


_LAMP_HEIGHT = 2.7


def _lantern_parts(palette: _Palette) -> Parts:
    """A lamp post, base at the origin; its light hangs at ``_LAMP_HEIGHT``."""
    return [
        (palette.iron, prim.cylinder(0.07, 2.5, 6)),
        (palette.iron, (prim.cone(0.24, 0.22, 4), prim.translation((0.0, 2.9, 0.0)))),
        (palette.lamp, (prim.box((0.26, 0.36, 0.26)), prim.translation((0.0, _LAMP_HEIGHT, 0.0)))),
    ]


def _coin_mesh() -> Mesh:
    coin = prim.cylinder(0.32, 0.07, 14)
    return prim.merge(
        [(coin, prim.rotation((1.0, 0.0, 0.0), 90.0) @ prim.translation((0.0, -0.035, 0.0)))],
        "coin",
    )


# ----------------------------------------------------------------------- layout helpers


def _bank_frame(river: River, z: float, offset: float, toward: float) -> np.ndarray:
    """A frame at the given river point whose +X points across the river to bank ``toward``.

    Its -Z runs downstream for toward = -1 and upstream for toward = +1.
    """
    x, z = river.to_xz(z, offset)
    heading = float(river.heading_deg(z)) + (180.0 if toward > 0 else 0.0)
    return prim.placement((float(x), river.water_level, float(z)), heading)


def _to_world(frame: np.ndarray, local: Sequence[float]) -> np.ndarray:
    return frame[:3, :3] @ np.asarray(local, dtype=np.float64) + frame[:3, 3]


def _frame_heading(frame: np.ndarray) -> float:
    forward = -frame[:3, 2]
    return float(_heading_deg(forward[0], forward[2]))


@dataclass
class _Builder:
    """Collects batches, colliders and lights while the layout is laid out."""

    palette: _Palette
    batches: list[Batch] = field(default_factory=list)
    obstacles: list[BoxCollider | CircleCollider] = field(default_factory=list)
    lanterns: list[np.ndarray] = field(default_factory=list)  # lantern base positions

    def add(self, batches: Iterable[Batch]) -> tuple[int, ...]:
        first = len(self.batches)
        self.batches.extend(batches)
        return tuple(range(first, len(self.batches)))

    def post(
        self, base: np.ndarray, radius: float, heights: tuple[float, float], kind: str
    ) -> None:
        centre = (float(base[0]), float(base[2]))
        self.obstacles.append(CircleCollider(centre, radius, heights, kind))


@dataclass(frozen=True)
class _Jetty:
    frame: np.ndarray
    mooring: Pose
    deck_centre: np.ndarray
    landing: np.ndarray  # landward end of the deck
    boarding: np.ndarray  # the deck's river edge, by the moored gondola


_DECK_OUT, _DECK_IN, _DECK_LENGTH = 2.5, 2.0, 9.0  # from the waterline, along the river


def _jetty(build: _Builder, river: River, z: float, side: float, flag: Sequence[float]) -> _Jetty:
    """A wooden jetty on bank ``side`` under a ``flag`` of its colour, with posts and
    striped mooring poles standing in the water."""
    palette = build.palette
    frame = _bank_frame(river, z, side * river.half_width, side)
    deck_top = river.bank_height + 0.05
    deck_local = np.array([0.5 * (_DECK_IN - _DECK_OUT), deck_top - 0.125, 0.0])
    floor = -river.bank_height - 0.2
    flag_foot = np.array([_DECK_IN - 0.4, deck_top, -0.5 * _DECK_LENGTH + 0.4])
    parts: Parts = [
        (
            palette.wood,
            (prim.box((_DECK_IN + _DECK_OUT, 0.25, _DECK_LENGTH)), prim.translation(deck_local)),
        ),
        (palette.iron, _rod(flag_foot, flag_foot + [0.0, 5.5, 0.0], 0.05)),
        (palette.cloth, (prim.box((0.04, 0.9, 1.4)), prim.translation(flag_foot + [0, 5.0, 0.72]))),
    ]
    posts = [
        (np.array([-_DECK_OUT + 0.2, floor, along]), 0.14, deck_top, "post")
        for along in (-4.0, 0.0, 4.0)
    ]
    posts += [
        (np.array([-MOORING_FROM_EDGE - 1.3, floor, along]), 0.13, floor + 4.2, "pole")
        for along in (-6.0, 6.0)
    ]
    for base, radius, top, kind in posts:
        surface = palette.wood if kind == "post" else palette.stripes
        parts.append((surface, (prim.cylinder(radius, top - floor, 8), prim.translation(base))))
        build.post(_to_world(frame, base), radius, (floor, top), kind)
    build.add(
        _Model.build("jetty", parts).batches(frame, {palette.cloth: np.array([[*flag, 1.0]])})
    )
    deck_centre = _to_world(frame, deck_local)
    build.obstacles.append(
        BoxCollider(
            _xyz(deck_centre),
            (0.5 * (_DECK_IN + _DECK_OUT), 0.125, 0.5 * _DECK_LENGTH),
            _frame_heading(frame),
            "jetty",
        )
    )
    build.lanterns += [
        _to_world(frame, (-_DECK_OUT + 0.3, deck_top, along)) for along in (-4.3, 4.3)
    ]
    mooring = _to_world(frame, (-MOORING_FROM_EDGE, 0.0, 0.0))
    return _Jetty(
        frame=frame,
        mooring=Pose(_xyz(mooring), float(river.heading_deg(float(mooring[2])))),
        deck_centre=deck_centre + np.array([0.0, 0.125, 0.0]),
        landing=_to_world(frame, (_DECK_IN - 0.5, deck_top, 0.0)),
        boarding=_to_world(frame, (-_DECK_OUT + 0.5, deck_top, 1.0)),
    )


def _bridge(build: _Builder, river: River) -> Bridge:
    """An arched footbridge across the river at ``BRIDGE_Z`` on two stone piers."""
    palette = build.palette
    frame = _bank_frame(river, BRIDGE_Z, 0.0, 1.0)
    half_span, rise, width, thickness = 13.5, 2.6, 2.6, 0.3
    base = river.bank_height + 0.05

    def deck_y(x: np.ndarray) -> np.ndarray:
        return base + rise * (1.0 - (x / half_span) ** 2)

    xs = np.linspace(-half_span, half_span, 25)
    arch = np.stack([xs, deck_y(xs), np.zeros_like(xs)], axis=1)
    slab = np.array([[-0.5, -thickness], [0.5, -thickness], [0.5, 0.0], [-0.5, 0.0]]) * [width, 1]
    rail = np.array([[-0.05, 0.95], [0.05, 0.95], [0.05, 1.05], [-0.05, 1.05]])
    parts: Parts = [(palette.wood, prim.sweep(arch, slab, closed=True, name="deck"))]
    for side in (-1.0, 1.0):
        parts.append(
            (
                palette.wood,
                prim.sweep(arch, rail + [side * 0.55 * width, 0.0], closed=True, name="rail"),
            )
        )
        for x in np.linspace(-half_span + 0.3, half_span - 0.3, 15):
            foot = (x, float(deck_y(x)), side * 0.55 * width)
            parts.append((palette.wood, _rod(foot, (x, float(deck_y(x)) + 1.0, foot[2]), 0.05)))
    colliders = []
    heading = _frame_heading(frame)
    pier_x, floor = 5.2, -river.bank_height - 0.2
    for side in (-1.0, 1.0):
        top = float(deck_y(pier_x)) - thickness
        centre = np.array([side * pier_x, 0.5 * (top + floor), 0.0])
        size = (1.2, top - floor, width + 0.2)
        parts.append((palette.stone, (prim.box(size), prim.translation(centre))))
        colliders.append(
            BoxCollider(_xyz(_to_world(frame, centre)), _xyz(0.5 * np.array(size)), heading, "pier")
        )
        end_x = side * (half_span - 0.8)
        build.lanterns.append(_to_world(frame, (end_x, float(deck_y(end_x)), -0.5 * width - 0.35)))
    for x0, x1 in zip(xs[:-1:4], xs[4::4], strict=True):
        y0, y1 = sorted((float(deck_y(x0)), float(deck_y(x1))))
        centre = np.array([0.5 * (x0 + x1), 0.5 * (y0 - thickness + y1 + 1.05), 0.0])
        half = (0.5 * (x1 - x0), 0.5 * (y1 + 1.05 - y0 + thickness), 0.5 * width)
        colliders.append(BoxCollider(_xyz(_to_world(frame, centre)), _xyz(half), heading, "bridge"))
    build.add(_Model.build("bridge", parts).batches(frame))
    build.obstacles += colliders
    return Bridge(
        centre=_xyz(_to_world(frame, (0.0, base + rise, 0.0))),
        heading_deg=heading,
        span=2.0 * half_span,
        width=width,
        clearance=float(deck_y(pier_x)) - thickness - river.water_level,
        colliders=tuple(colliders),
    )


# ----------------------------------------------------------------------------- houses


@dataclass(frozen=True)
class _House:
    style: int
    position: np.ndarray  # on the ground below the lowest footprint corner
    heading_deg: float
    scale: np.ndarray  # (3,)
    wall_tint: tuple[float, float, float]
    roof_tint: tuple[float, float, float]
    door_tint: tuple[float, float, float]

    def collider(self) -> BoxCollider:
        return _house_box(self.style, self.position, self.heading_deg, self.scale)


def _house_box(
    style: int, position: np.ndarray, heading_deg: float, scale: np.ndarray
) -> BoxCollider:
    """A house's bounds from the ground at ``position`` up to its ridge."""
    shape = _HOUSE_STYLES[style]
    size = np.array([shape.width, shape.wall_height + shape.rise, shape.depth]) * scale
    centre = np.asarray(position) + np.array([0.0, 0.5 * size[1], 0.0])
    return BoxCollider(_xyz(centre), _xyz(0.5 * size), heading_deg, "house")


_WALL_COLOURS = np.array(
    [
        (0.93, 0.76, 0.48),
        (0.86, 0.52, 0.40),
        (0.95, 0.72, 0.66),
        (0.96, 0.92, 0.80),
        (0.80, 0.84, 0.86),
        (0.92, 0.84, 0.56),
        (0.78, 0.44, 0.32),
        (0.98, 0.97, 0.94),
    ]
)
_ROOF_COLOURS = np.array(
    [
        (0.74, 0.34, 0.22),
        (0.64, 0.30, 0.20),
        (0.48, 0.30, 0.24),
        (0.42, 0.42, 0.44),
        (0.80, 0.45, 0.28),
    ]
)
_DOOR_COLOURS = np.array(
    [(0.55, 0.38, 0.25), (0.25, 0.42, 0.30), (0.26, 0.34, 0.52), (0.60, 0.20, 0.18)]
)


def _house_at(
    terrain: Terrain,
    rng: np.random.Generator,
    z: float,
    side: float,
    style: int,
    scale: np.ndarray,
    setback: float,
    wall_tint: Sequence[float] | None = None,
) -> _House:
    """A house facing the river with its front ``setback`` metres from the centreline."""
    river = terrain.river
    depth = _HOUSE_STYLES[style].depth * scale[2]
    x, z = river.to_xz(z, side * (setback + 0.5 * depth))
    heading = float(river.heading_deg(z)) + (90.0 if side > 0 else -90.0)
    footprint = _house_box(style, np.array([float(x), 0.0, float(z)]), heading, scale)
    ground = terrain.height_at(*footprint.corners_xz().T).min()

    def pick(colours: np.ndarray) -> tuple[float, float, float]:
        return _xyz(colours[rng.integers(len(colours))])

    return _House(
        style,
        np.array([float(x), float(ground), float(z)]),
        heading,
        scale,
        _xyz(wall_tint) if wall_tint is not None else pick(_WALL_COLOURS),
        pick(_ROOF_COLOURS),
        pick(_DOOR_COLOURS),
    )


def _place_houses(
    terrain: Terrain,
    rng: np.random.Generator,
    reserved: Sequence[tuple[float, float, float]],
    special: Sequence[_House],
) -> list[_House]:
    """Rows of houses along both banks, skipping ``reserved`` (z0, z1, side) stretches."""
    houses = list(special)

    def add(house: _House) -> None:
        footprint = house.collider()
        slope = np.ptp(terrain.height_at(*footprint.corners_xz().T))
        if slope < _MAX_HOUSE_SLOPE and not any(
            footprint.overlaps_xz(other.collider(), 0.75) for other in houses
        ):
            houses.append(house)

    first_row = terrain.flat_width + 1.2
    margin = 12.0
    for side in (-1.0, 1.0):
        z = -MAP_EXTENT + margin
        while z < MAP_EXTENT - margin:
            style = int(rng.integers(len(_HOUSE_STYLES)))
            scale = rng.uniform([0.85, 0.85, 0.9], [1.2, 1.25, 1.1])
            width = _HOUSE_STYLES[style].width * scale[0]
            blocked = [
                z1 for z0, z1, s in reserved if s in (0.0, side) and z0 < z + width and z < z1
            ]
            if blocked:
                z = max(blocked) + 1.0
                continue
            if z + width > MAP_EXTENT - margin:
                break
            front = _house_at(
                terrain, rng, z + 0.5 * width, side, style, scale, first_row + rng.uniform(0.0, 1.5)
            )
            add(front)
            if rng.random() < 0.6:
                back_style = int(rng.integers(len(_HOUSE_STYLES)))
                back_scale = rng.uniform([0.85, 0.85, 0.9], [1.15, 1.2, 1.1])
                setback = (
                    first_row + _HOUSE_STYLES[style].depth * scale[2] + 5.0 + rng.uniform(0.0, 4.0)
                )
                add(
                    _house_at(
                        terrain,
                        rng,
                        z + 0.5 * width + rng.uniform(-1.5, 1.5),
                        side,
                        back_style,
                        back_scale,
                        setback,
                    )
                )
            z += width + rng.uniform(1.0, 4.5)
    return houses


def _house_batches(houses: Sequence[_House], palette: _Palette) -> list[Batch]:
    batches = []
    for index, style in enumerate(_HOUSE_STYLES):
        members = [h for h in houses if h.style == index]
        if not members:
            continue
        matrices = prim.placement(
            np.array([h.position for h in members]),
            np.array([h.heading_deg for h in members]),
            np.array([h.scale for h in members]),
        )

        def tints(attribute: str, members: list[_House] = members) -> np.ndarray:
            return np.array([(*getattr(h, attribute), 1.0) for h in members])

        model = _Model.build(f"house {index}", _house_parts(style, palette))
        batches += model.batches(
            matrices,
            {
                palette.plaster: tints("wall_tint"),
                palette.roof: tints("roof_tint"),
                palette.wood: tints("door_tint"),
            },
        )
    return batches


# ------------------------------------------------------------------------------ trees


def _forest_region(river: River) -> Region:
    """The dense forest: a band of the east bank downstream of the friend's place."""
    z = np.linspace(*FOREST_Z, 22)
    outer = 110.0 + 15.0 * np.sin(z / 9.0)
    inner_x, inner_z = river.to_xz(z, np.full_like(z, 18.0))
    outer_x, outer_z = river.to_xz(z[::-1], outer[::-1])
    outline = np.column_stack(
        [
            np.concatenate([inner_x, np.minimum(outer_x, MAP_EXTENT - 3.0)]),
            np.concatenate([inner_z, outer_z]),
        ]
    )
    return Region(outline)


def _place_trees(
    terrain: Terrain,
    rng: np.random.Generator,
    forest: Region,
    houses: Sequence[BoxCollider],
    clearings: Sequence[tuple[float, float, float]],
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Trees on a jittered grid kept by a density map: sparse groves, a dense forest.

    Returns, per species, the (K, 3) base positions and (K,) scales.
    """
    spacing = 2.5
    axis = np.arange(-MAP_EXTENT + 2.0, MAP_EXTENT - 2.0, spacing)
    x, z = (g.ravel() for g in np.meshgrid(axis, axis))
    x = x + rng.uniform(-0.4, 0.4, x.shape) * spacing
    z = z + rng.uniform(-0.4, 0.4, z.shape) * spacing
    groves = np.column_stack(
        [np.full(3, 1.0), rng.uniform(-0.05, 0.05, (3, 2)), rng.uniform(0, 2 * np.pi, 3)]
    )
    grove = 0.5 + _waves(x, z, groves) / 6.0
    in_forest = forest.contains(x, z)
    density = np.where(
        in_forest,
        0.92,
        0.03 + 0.3 * _smoothstep(0.62, 0.9, grove) + 0.12 * _smoothstep(120.0, 190.0, np.abs(x)),
    )
    river = terrain.river
    density[river.distance(x, z) < river.half_width + river.bank_slope + 5.0] = 0.0
    for house in houses:
        density[house.contains_xz(x, z, margin=2.0)] = 0.0
    for cx, cz, radius in clearings:
        density[np.hypot(x - cx, z - cz) < radius] = 0.0
    keep = rng.random(x.shape) < density
    x, z, in_forest = x[keep], z[keep], in_forest[keep]
    roll = rng.random(x.shape)
    species = np.where(
        in_forest, np.where(roll < 0.72, 0, 1), np.where(roll < 0.3, 0, np.where(roll < 0.78, 1, 2))
    )
    scales = np.where(in_forest, rng.uniform(0.95, 1.45, x.shape), rng.uniform(0.7, 1.25, x.shape))
    # Sink each tree a little so it never floats on a slope.
    positions = np.column_stack([x, terrain.height_at(x, z) - 0.3, z])
    names = ("conifer", "broadleaf", "poplar")
    return {name: (positions[species == i], scales[species == i]) for i, name in enumerate(names)}


def _tree_batches(
    trees: Mapping[str, tuple[np.ndarray, np.ndarray]], rng: np.random.Generator, palette: _Palette
) -> list[Batch]:
    batches = []
    for species, (positions, scales) in trees.items():
        count = len(positions)
        if count == 0:
            continue
        matrices = prim.placement(positions, rng.uniform(0, 360, count), scales[:, None])
        green = rng.uniform([0.75, 0.8, 0.7], [1.0, 1.0, 0.95], (count, 3))
        foliage = np.column_stack([green, np.ones(count)])
        model = _Model.build(species, _tree_parts(species, palette))
        coarse = dict(_Model.build(f"{species}-far", _tree_parts(species, palette, True)).meshes)
        batches += [
            replace(batch, lods=((coarse[surface], _TREE_LOD_PIXELS),))
            for batch, (surface, _) in zip(
                model.batches(matrices, {palette.foliage: foliage}), model.meshes, strict=True
            )
        ]
    return batches


# ------------------------------------------------------------------------------ routes


def _route(river: River, start: Pose, finish: Pose) -> np.ndarray:
    """Waypoints from one mooring to another: out to mid-river, downstream, in to the jetty."""
    z0, z1 = start.position[2], finish.position[2]
    s0 = float(river.offset(start.position[0], z0))
    s1 = float(river.offset(finish.position[0], z1))
    z = np.linspace(z0, z1, max(2, int(abs(z1 - z0) / 3.0)))
    offset = s0 * (1.0 - _smoothstep(z0, z0 + 25.0, z)) + s1 * _smoothstep(z1 - 25.0, z1, z)
    x, z = river.to_xz(z, offset)
    return np.column_stack([x, np.full_like(x, river.water_level), z])


def _coins(river: River, rng: np.random.Generator, start_z: float, end_z: float) -> np.ndarray:
    """Coins every 9 m downstream, weaving across the channel, straight past the bridge."""
    z = np.arange(start_z + 22.0, end_z - 20.0, 9.0)
    weave = 3.0 * np.sin(0.21 * z + rng.uniform(0, 2 * np.pi))
    for landmark in (BRIDGE_Z, FRIEND_JETTY_Z):  # keep clear of piers and mooring poles
        weave *= _smoothstep(6.0, 16.0, np.abs(z - landmark))
    x, z = river.to_xz(z, weave)
    return np.column_stack([x, np.full_like(x, river.water_level + COIN_HOVER), z])


def _walk(
    terrain: Terrain,
    start: np.ndarray,
    landing: np.ndarray,
    boarding: np.ndarray,
    step: float = 1.0,
) -> np.ndarray:
    """A walk over the terrain from ``start`` to a jetty's ``landing``, then along its deck."""

    def leg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        t = np.linspace(0.0, 1.0, max(2, int(np.linalg.norm(b - a) / step) + 1))[:, None]
        return a + t * (b - a)

    over_ground = leg(start, landing)[:-1]
    over_ground[:, 1] = terrain.height_at(over_ground[:, 0], over_ground[:, 2])
    return np.vstack([over_ground, leg(landing, boarding)])


# ------------------------------------------------------------------------------- build


def _terrain_mesh(terrain: Terrain) -> tuple[Mesh, Chunks]:
    """The heightfield on a grid that follows the river: 1 m across the banks, coarser beyond.

    It reaches ``_SKIRT`` metres past the map so that views along the river end in fogged
    land rather than at the world's edge.
    """
    river, reach = terrain.river, MAP_EXTENT + _SKIRT
    skirt = np.linspace(MAP_EXTENT, reach, 6)[1:]
    z = np.concatenate([-skirt[::-1], np.linspace(-MAP_EXTENT, MAP_EXTENT, 161), skirt])
    centre = river.centre_x(z)[:, None]
    band, outer = 20.0, np.linspace(0.0, 1.0, 56)
    left = -reach + (centre - band + reach) * outer[None, :-1]
    middle = centre - band + 2.0 * band * np.linspace(0.0, 1.0, 41)[None, :]
    right = centre + band + (reach - centre - band) * outer[None, 1:]
    xs = np.hstack([left, middle, right])
    zs = np.broadcast_to(z[:, None], xs.shape)
    return prim.chunked_heightfield(terrain.height_at, xs, zs, name="terrain")


def _water_mesh(river: River) -> Mesh:
    """The water surface, a little wider than the channel so it meets the banks under grass."""
    z = np.linspace(-MAP_EXTENT - _SKIRT, MAP_EXTENT + _SKIRT, 241)
    path = np.column_stack([river.centre_x(z), np.full_like(z, river.water_level), z])
    return prim.ribbon(path, river.width + 2.4, name="water")


def _bank_paths(terrain: Terrain) -> Mesh:
    """Cobbled promenades along both banks, just above the flat bank top."""
    river = terrain.river
    z = np.linspace(-MAP_EXTENT, MAP_EXTENT, 201)
    inner = river.half_width + river.bank_slope + 0.5
    width = terrain.flat_width - 1.5 - inner
    paths = []
    for side in (-1.0, 1.0):
        x, zz = river.to_xz(z, side * (inner + 0.5 * width))
        y = np.full_like(x, river.water_level + river.bank_height + 0.04)
        paths.append(prim.ribbon(np.column_stack([x, y, zz]), width, name="promenade"))
    return prim.merge(paths, "promenade")


def _bank_lanterns(river: River, skip: Sequence[tuple[float, float, float]]) -> list[np.ndarray]:
    """Lamp posts every 16 m along both promenades, except where ``skip`` (z0, z1, side) says."""
    lanterns = []
    offset = river.half_width + river.bank_slope + 0.8
    for side in (-1.0, 1.0):
        for z in np.arange(-MAP_EXTENT + 12.0, MAP_EXTENT - 11.0, 16.0):
            if any(z0 <= z <= z1 and s in (0.0, side) for z0, z1, s in skip):
                continue
            x, zz = river.to_xz(z, side * offset)
            lanterns.append(np.array([float(x), river.water_level + river.bank_height, float(zz)]))
    return lanterns


def _viewpoints(
    landmarks: Mapping[str, np.ndarray], river: River, terrain: Terrain, gondola: Pose
) -> tuple[Viewpoint, ...]:
    """Camera poses for screenshots and benchmarks."""
    forward = gondola.forward
    start = np.asarray(gondola.position)

    def bank(z: float, offset: float, height: float) -> np.ndarray:
        x, zz = river.to_xz(z, offset)
        return np.array([float(x), float(terrain.height_at(x, zz)) + height, float(zz)])

    forest_z = 0.5 * sum(FOREST_Z)
    views = {
        "overview": look_at(bank(UPSTREAM_JETTY_Z - 35.0, -55.0, 45.0), bank(-50.0, 0.0, 0.0)),
        "start": look_at(start - 9.0 * forward + [0.0, 3.2, 0.0], start + 25.0 * forward),
        "village": look_at(bank(BRIDGE_Z - 38.0, 13.0, 1.7), bank(BRIDGE_Z - 5.0, -22.0, 4.0)),
        "bridge": look_at(bank(BRIDGE_Z - 40.0, 0.0, 2.4), landmarks["bridge"]),
        "forest": look_at(bank(forest_z - 25.0, -3.0, 2.4), bank(forest_z + 10.0, 60.0, 6.0)),
        "friend": look_at(bank(FRIEND_JETTY_Z - 30.0, -3.0, 2.4), landmarks["friend"] + [0, 2, 0]),
        "home": look_at(bank(HOME_JETTY_Z - 30.0, 3.0, 2.4), landmarks["home"] + [0, 2, 0]),
    }
    return tuple(Viewpoint(name, pose) for name, pose in views.items())


def _customer(terrain: Terrain, start: _Jetty, side: float) -> tuple[Pose, np.ndarray]:
    """The customer's start up the bank and walk to the gondola.

    The gondola moors heading downstream, so the start jetty's bank is on the player's
    right; the customer comes from further that way, a little ahead, so they walk into view.
    """
    x, z = terrain.river.to_xz(UPSTREAM_JETTY_Z + 12.0, side * 34.0)
    begin = np.array([float(x), float(terrain.height_at(x, z)), float(z)])
    walk = _walk(terrain, begin, start.landing, start.boarding)
    towards = walk[1] - walk[0]
    return Pose(_xyz(begin), float(_heading_deg(towards[0], towards[2]))), walk


def _friend(terrain: Terrain, jetty: _Jetty) -> Pose:
    """The friend waits on the bank behind the jetty, looking out over the river."""
    ground = _to_world(jetty.frame, (_DECK_IN + 2.0, 0.0, 1.5))
    ground[1] = terrain.height_at(ground[0], ground[2])
    riverwards = -jetty.frame[:3, 0]
    return Pose(_xyz(ground), float(_heading_deg(riverwards[0], riverwards[2])))


def _lights(
    build: _Builder, skip: Sequence[tuple[float, float, float]], river: River, start: Pose
) -> tuple[PointLight, ...]:
    """Lanterns on the jetties, the bridge and the promenades, one point light each.

    Ordered by distance from the start, so a renderer that takes the first N lights lights
    the ride's beginning best.
    """
    start_point = np.asarray(start.position)
    bases = [*build.lanterns, *_bank_lanterns(river, skip)]
    bases = np.array(sorted(bases, key=lambda p: float(np.linalg.norm(p - start_point))))
    build.add(
        _Model.build("lantern", _lantern_parts(build.palette)).batches(prim.placement(bases, 0.0))
    )
    for base in bases:
        build.post(base, 0.07, (float(base[1]), float(base[1]) + 3.0), "lantern")
    return tuple(PointLight((float(b[0]), float(b[1]) + _LAMP_HEIGHT, float(b[2]))) for b in bases)


def _people(
    build: _Builder, friend: Pose, customer: Pose, gondola: Pose
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The friend, the customer and the gondola; returns the customer's and gondola's batches."""
    palette = build.palette
    person = _person_parts(palette.cloth, palette)
    build.add(
        _Model.build("friend", person).batches(
            friend.matrix(), {palette.cloth: np.array([[0.35, 0.62, 0.38, 1.0]])}
        )
    )
    customer_batches = build.add(
        _Model.build("customer", person).batches(
            customer.matrix(), {palette.cloth: np.array([[0.28, 0.38, 0.72, 1.0]])}
        )
    )
    gondola_batches = build.add(
        _Model.build("gondola", _gondola_parts(palette)).batches(gondola.matrix())
    )
    return customer_batches, gondola_batches


def _xyz(point: Sequence[float]) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in point)
    return x, y, z


_SUN = Sun(direction=(0.62, 0.47, -0.63))  # low in the north-east: long shadows across the river
_ENVIRONMENT = Environment(
    sky_zenith=(0.26, 0.46, 0.84),
    sky_horizon=(0.78, 0.86, 0.95),
    ground_color=(0.32, 0.30, 0.22),
    ambient_intensity=0.55,
    fog_color=(0.74, 0.81, 0.90),
    fog_density=0.003,
)


def build_canal_village(seed: int = 1) -> CanalVillage:
    """The canal village for ``seed``: the same seed gives the same arrays, bit for bit."""
    terrain = _make_terrain(seed)
    river = terrain.river
    palette = _palette()
    build = _Builder(palette)
    terrain_mesh, terrain_chunks = _terrain_mesh(terrain)
    # The ground only receives shadows: its slopes are gentler than the sun is high, so it
    # could not shadow itself, and leaving it out keeps the shadow pass cheap.
    build.add(
        [
            Batch(
                terrain_mesh,
                palette.grass.material,
                np.eye(4),
                casts_shadow=False,
                name="terrain",
                chunks=terrain_chunks,
            ),
            Batch(
                _water_mesh(river),
                palette.water.material,
                np.eye(4),
                casts_shadow=False,
                name="water",
            ),
            *_Model.build("promenade", [(palette.cobbles, _bank_paths(terrain))]).batches(
                np.eye(4), casts_shadow=False
            ),
        ]
    )
    start_side, friend_side, home_side, forest_side = -1.0, 1.0, -1.0, 1.0
    start = _jetty(build, river, UPSTREAM_JETTY_Z, start_side, flag=(0.95, 0.95, 0.9))
    friend_jetty = _jetty(build, river, FRIEND_JETTY_Z, friend_side, flag=(0.25, 0.45, 0.95))
    home_jetty = _jetty(build, river, HOME_JETTY_Z, home_side, flag=(0.9, 0.2, 0.15))
    bridge = _bridge(build, river)
    customer, walk = _customer(terrain, start, start_side)

    rng_houses = _rng(seed, "houses")
    landmark_houses = [
        _house_at(
            terrain,
            rng_houses,
            FRIEND_JETTY_Z,
            friend_side,
            4,
            np.ones(3),
            terrain.flat_width + 1.2,
            wall_tint=(0.55, 0.70, 0.88),
        ),
        _house_at(
            terrain,
            rng_houses,
            HOME_JETTY_Z,
            home_side,
            1,
            np.array([1.1, 1.1, 1.0]),
            terrain.flat_width + 1.2,
            wall_tint=(0.86, 0.36, 0.30),
        ),
    ]
    # Stretches of bank (z0, z1, side; side 0 for both) kept free of houses.
    reserved = [
        (BRIDGE_Z - 9.0, BRIDGE_Z + 9.0, 0.0),
        (UPSTREAM_JETTY_Z - 9.0, UPSTREAM_JETTY_Z + 18.0, start_side),
        (FRIEND_JETTY_Z - 8.0, FRIEND_JETTY_Z + 8.0, friend_side),
        (HOME_JETTY_Z - 8.0, HOME_JETTY_Z + 8.0, home_side),
        (FOREST_Z[0] - 4.0, FOREST_Z[1] + 4.0, forest_side),
    ]
    houses = _place_houses(terrain, rng_houses, reserved, landmark_houses)
    build.add(_house_batches(houses, palette))
    house_boxes = tuple(h.collider() for h in houses)

    forest = _forest_region(river)
    jetty_decks = (start.deck_centre, friend_jetty.deck_centre, home_jetty.deck_centre)
    clearings = [(float(p[0]), float(p[2]), 14.0) for p in jetty_decks]
    clearings.append((bridge.centre[0], bridge.centre[2], 18.0))
    clearings += [(float(p[0]), float(p[2]), 3.0) for p in walk[::3]]
    rng_trees = _rng(seed, "trees")
    trees = _place_trees(terrain, rng_trees, forest, house_boxes, clearings)
    build.add(_tree_batches(trees, rng_trees, palette))
    trunks = np.vstack(
        [
            np.column_stack([p[:, 0], p[:, 2], _TRUNK_RADIUS[name] * s])
            for name, (p, s) in trees.items()
        ]
    )

    unlit = [(BRIDGE_Z - 8.0, BRIDGE_Z + 8.0, 0.0), (*FOREST_Z, forest_side)]
    unlit += [
        (z - 8.0, z + 8.0, side)
        for z, side in (
            (UPSTREAM_JETTY_Z, start_side),
            (FRIEND_JETTY_Z, friend_side),
            (HOME_JETTY_Z, home_side),
        )
    ]
    lights = _lights(build, unlit, river, start.mooring)

    coins = _coins(river, _rng(seed, "coins"), UPSTREAM_JETTY_Z, HOME_JETTY_Z)
    coin_turns = _rng(seed, "coin turns").uniform(0.0, 360.0, len(coins))
    build.add(
        # Small hovering tokens: their shadows on the water would not be seen, and as moving
        # casters spread along the whole river they would cost a full shadow-map update.
        _Model.build("coin", [(palette.gold, _coin_mesh())]).batches(
            prim.placement(coins, coin_turns), casts_shadow=False
        )
    )
    friend = _friend(terrain, friend_jetty)
    customer_batches, gondola_batches = _people(build, friend, customer, start.mooring)

    destinations = (
        Destination(
            "friend",
            "the friend's place",
            _xyz(friend_jetty.deck_centre),
            12.0,
            friend_jetty.mooring,
            _xyz(friend_jetty.boarding),
        ),
        Destination(
            "home",
            "the customer's house",
            _xyz(home_jetty.deck_centre),
            12.0,
            home_jetty.mooring,
            _xyz(home_jetty.boarding),
        ),
    )
    routes = tuple(
        Route(
            d.name,
            _route(river, start.mooring, d.mooring),
            np.flatnonzero(coins[:, 2] < d.mooring.position[2] - 15.0),
        )
        for d in destinations
    )
    landmarks = {
        "bridge": np.asarray(bridge.centre),
        "friend": friend_jetty.deck_centre,
        "home": home_jetty.deck_centre,
    }
    sound_x, sound_z = river.to_xz(-MAP_EXTENT + 10.0, 0.0)
    return CanalVillage(
        seed=seed,
        scene=Scene(
            tuple(build.batches), _SUN, _ENVIRONMENT, lights, name=f"canal village (seed {seed})"
        ),
        terrain=terrain,
        river=river,
        extent=MAP_EXTENT,
        houses=house_boxes,
        obstacles=(*house_boxes, *build.obstacles),
        tree_trunks=trunks,
        bridge=bridge,
        gondola_start=start.mooring,
        customer_start=customer,
        customer_walk=walk,
        boarding_point=_xyz(start.boarding),
        friend=friend,
        destinations=destinations,
        routes=routes,
        coins=coins,
        forest=forest,
        sound_source=(float(sound_x), river.water_level, float(sound_z)),
        viewpoints=_viewpoints(landmarks, river, terrain, start.mooring),
        gondola_batches=gondola_batches,
        customer_batches=customer_batches,
    )
