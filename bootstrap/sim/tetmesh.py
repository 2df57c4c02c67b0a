"""Tetrahedral meshes of the catalog shapes, for the probe's FEM soft body (pure numpy).

PyBullet ships no tetrahedral meshes of our objects, so they are generated at run time
from the catalog geometry: a structured grid of hexahedra in a reference space is split
into tetrahedra and mapped onto the shape,

* box: the grid itself, scaled to ``(x, y, height)``;
* cylinder: a square cross-section mapped onto the disc by the elliptical grid mapping
  ``(u, v) -> (u sqrt(1 - v^2/2), v sqrt(1 - u^2/2))``, stacked along the height;
* sphere: the cube mapped onto the ball by its 3-D analogue;
* tube: a polar grid (angle, radius, height), periodic in the angle.

Every hexahedron is split into the 6 tetrahedra of Kuhn's triangulation (all share the
hexahedron's diagonal from its lowest to its highest grid corner), which is conforming
across neighbouring hexahedra, also across the tube's periodic seam.  Grids have an odd
number of nodes across the round shapes so that nodes lie on the extreme points
(``+-r`` along x and y, the sphere's poles): the mesh's bounding box equals the
catalog size.  Boundary nodes lie on the true surface, so round shapes are inscribed
polyhedra whose volume is a few per cent below the analytic one.  Grids are small (at
most 5 nodes per axis, 120-125 nodes): a PyBullet FEM step costs about 1 ms at that size.

For the softness probe a `GripPatch` (the fingertip pads' footprint, squeezing along x
at mid-height) moves the grid levels nearest to the pads' edges onto them
(`snap_levels`), so that pads of one size grasp whole rows of nodes on every object.

Frame: the object's own, metres, origin at the centre of the bottom face, z along the
height (for the sphere z from 0 to the diameter).  Tetrahedra are positively oriented
(``det[x1 - x0, x2 - x0, x3 - x0] > 0``), the orientation for which Bullet's boundary
faces (``btSoftBodyHelpers::generateBoundaryFaces``) point outwards.

`write_vtk` writes the legacy ASCII VTK unstructured grid that
``btSoftBodyHelpers::CreateFromVtkFile`` (``pybullet.loadSoftBody`` of a ``.vtk`` file)
reads: that reader takes every non-empty line after ``POINTS`` as one point and every
line after ``CELLS`` as one ``4 a b c d`` cell, so one item per line is required.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np

from bootstrap.shapes import Shape

MAX_NODES_PER_AXIS = 5
"""Default grid resolution: at most this many nodes along any axis (125 nodes at most)."""

TUBE_ANGULAR_NODES = 12
"""Nodes around a tube (a multiple of 4, so that nodes lie on +-x and +-y)."""


def _kuhn_tetras() -> np.ndarray:
    """Corner offsets (6, 4, 3) of the Kuhn triangulation of the unit cube."""
    tetras = []
    for order in itertools.permutations(range(3)):
        corner = [0, 0, 0]
        path = [tuple(corner)]
        for axis in order:
            corner[axis] = 1
            path.append(tuple(corner))
        tetras.append(path)
    return np.array(tetras, dtype=np.int64)


class ShapeSpec(Protocol):
    """What this module needs of a catalog object (see `bootstrap.catalog.ObjectSpec`)."""

    shape: Shape
    size_mm: Sequence[float]


@dataclass(frozen=True)
class TetMesh:
    """A tetrahedral mesh.

    Attributes
    ----------
    nodes : ndarray, shape (n, 3)
        Node positions (m), object frame (see the module docstring).
    tetras : ndarray of int, shape (m, 4)
        Node indices of each tetrahedron, positively oriented.
    """

    nodes: np.ndarray
    tetras: np.ndarray

    @property
    def volumes_m3(self) -> np.ndarray:
        """Signed volume (m^3) of each tetrahedron, shape (m,); all > 0."""
        return tetra_volumes(self.nodes, self.tetras)

    @property
    def volume_m3(self) -> float:
        """Total volume (m^3)."""
        return float(self.volumes_m3.sum())

    @property
    def bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corner (m) of the axis-aligned bounding box, each shape (3,)."""
        return self.nodes.min(axis=0), self.nodes.max(axis=0)


def tetra_volumes(nodes: np.ndarray, tetras: np.ndarray) -> np.ndarray:
    """Signed volumes ``det[x1 - x0, x2 - x0, x3 - x0] / 6``.

    Parameters
    ----------
    nodes : ndarray, shape (n, 3)
    tetras : ndarray of int, shape (m, 4)

    Returns
    -------
    ndarray, shape (m,)
    """
    corners = nodes[tetras]
    edges = corners[:, 1:, :] - corners[:, :1, :]
    return np.linalg.det(edges) / 6.0


def boundary_faces(tetras: np.ndarray) -> np.ndarray:
    """Triangles (k, 3) that belong to exactly one tetrahedron: the mesh's surface."""
    faces = np.concatenate([tetras[:, [1, 0, 2]], tetras[:, [3, 0, 1]], tetras[:, [3, 1, 2]], tetras[:, [2, 0, 3]]])
    keys = np.sort(faces, axis=1)
    _, first, counts = np.unique(keys, axis=0, return_index=True, return_counts=True)
    return faces[first[counts == 1]]


def boundary_nodes(tetras: np.ndarray) -> np.ndarray:
    """Sorted indices of the nodes on the mesh's surface."""
    return np.unique(boundary_faces(tetras))


def grid_tetras(shape: tuple[int, int, int], periodic_axis: int | None = None) -> np.ndarray:
    """Kuhn tetrahedra (m, 4) of a structured node grid, node index ``ravel_multi_index``.

    Parameters
    ----------
    shape : tuple of 3 int
        Nodes per axis (each >= 2).
    periodic_axis : int or None
        An axis whose last layer of cells wraps around to its first node layer
        (the tube's angle); that axis then has ``shape[axis]`` cells, not one less.
    """
    cells = [n - 1 for n in shape]
    if periodic_axis is not None:
        cells[periodic_axis] = shape[periodic_axis]
    cell_origins = np.stack(np.meshgrid(*(np.arange(c) for c in cells), indexing="ij"), axis=-1).reshape(-1, 3)
    corners = cell_origins[:, None, None, :] + _kuhn_tetras()[None, :, :, :]  # (cells, 6, 4, 3)
    if periodic_axis is not None:
        corners[..., periodic_axis] %= shape[periodic_axis]
    flat = np.ravel_multi_index(tuple(np.moveaxis(corners, -1, 0)), shape)
    return flat.reshape(-1, 4)


def _orient(nodes: np.ndarray, tetras: np.ndarray) -> np.ndarray:
    """Tetrahedra with two nodes swapped where the volume is negative."""
    tetras = tetras.copy()
    negative = tetra_volumes(nodes, tetras) < 0
    tetras[negative, 0], tetras[negative, 1] = tetras[negative, 1], tetras[negative, 0].copy()
    return tetras


def _largest_odd(max_nodes: int) -> int:
    """The largest odd node count not above ``max_nodes``."""
    return max_nodes if max_nodes % 2 == 1 else max_nodes - 1


def _odd_nodes(length_m: float, spacing_m: float, max_nodes: int) -> int:
    """The odd node count >= 3 nearest to one node per ``spacing_m``, at most ``max_nodes``."""
    wanted = 2 * round(length_m / spacing_m / 2.0) + 1
    return max(3, min(wanted, _largest_odd(max_nodes)))


def snap_levels(levels: np.ndarray, targets: Sequence[float], min_gap_fraction: float = 0.25) -> np.ndarray:
    """Move the interior grid level nearest to each target onto it.

    Used to put node rows exactly on the edges of a fingertip pad, so that a pad of a
    given size grasps whole rows of nodes whatever the object's size.  The first, last
    and (odd count) middle level never move; a target is skipped when moving would
    leave a gap below ``min_gap_fraction`` of the uniform spacing or break the order.

    Parameters
    ----------
    levels : ndarray, shape (n,)
        Increasing grid coordinates.
    targets : sequence of float
        Coordinates that should be levels.

    Returns
    -------
    ndarray, shape (n,)
    """
    levels = np.array(levels, dtype=float)
    count = len(levels)
    spacing = (levels[-1] - levels[0]) / (count - 1)
    fixed = {0, count - 1} | ({count // 2} if count % 2 == 1 else set())
    for target in targets:
        if np.any(np.isclose(levels, target, rtol=0.0, atol=1e-12)):
            continue
        movable = [i for i in range(count) if i not in fixed]
        if not movable:
            continue
        index = min(movable, key=lambda i: abs(levels[i] - target))
        low, high = levels[index - 1], levels[index + 1]
        if low + min_gap_fraction * spacing <= target <= high - min_gap_fraction * spacing:
            levels[index] = target
    return levels


def _levels(count: int) -> np.ndarray:
    """``count`` equally spaced values from -1 to 1."""
    return np.linspace(-1.0, 1.0, count)


@dataclass(frozen=True)
class GripPatch:
    """A fingertip pad that will grasp the mesh: node rows are put on its edges.

    The pads squeeze along the object's x axis, centred at mid-height; ``across_m`` is
    the pad's extent along y and ``vertical_m`` along z (m).
    """

    across_m: float
    vertical_m: float


def box_mesh(
    size_m: Sequence[float], max_nodes_per_axis: int = MAX_NODES_PER_AXIS, patch: GripPatch | None = None
) -> TetMesh:
    """Box ``(x, y, height)`` (m), a grid of up to ``max_nodes_per_axis`` nodes per axis.

    With a ``patch``, the y and z axes get the full (odd) resolution and node rows on the
    patch's edges (`snap_levels`).
    """
    x, y, height = size_m
    spacing = max(x, y, height) / (max_nodes_per_axis - 1)
    counts = [_odd_nodes(length, spacing, max_nodes_per_axis) for length in (x, y, height)]
    ys = np.linspace(-y / 2, y / 2, counts[1])
    zs = np.linspace(0.0, height, counts[2])
    if patch is not None:
        counts[1] = counts[2] = _largest_odd(max_nodes_per_axis)
        ys = snap_levels(np.linspace(-y / 2, y / 2, counts[1]), (-patch.across_m / 2, patch.across_m / 2))
        zs = snap_levels(
            np.linspace(0.0, height, counts[2]), (height / 2 - patch.vertical_m / 2, height / 2 + patch.vertical_m / 2)
        )
    xs = np.linspace(-x / 2, x / 2, counts[0])
    grid = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    return TetMesh(grid, _orient(grid, grid_tetras(tuple(counts))))


def _disc(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elliptical grid mapping of the square [-1, 1]^2 onto the unit disc."""
    return u * np.sqrt(1.0 - v**2 / 2.0), v * np.sqrt(1.0 - u**2 / 2.0)


def _height_levels(height_m: float, count: int, patch: GripPatch | None) -> np.ndarray:
    """``count`` levels from 0 to the height, snapped to the patch's vertical edges."""
    levels = np.linspace(0.0, height_m, count)
    if patch is None:
        return levels
    half = patch.vertical_m / 2
    return snap_levels(levels, (height_m / 2 - half, height_m / 2 + half))


def cylinder_mesh(
    diameter_m: float,
    height_m: float,
    max_nodes_per_axis: int = MAX_NODES_PER_AXIS,
    patch: GripPatch | None = None,
) -> TetMesh:
    """Solid cylinder (m): a square grid mapped onto the disc, stacked along the height.

    A ``patch`` puts node layers on its vertical edges; across, the disc's boundary nodes
    next to the x axis lie at ``y = +-0.35 r``, inside any pad wider than that.
    """
    # The disc always gets the full resolution: a 3 x 3 grid is a poor circle.
    across = _largest_odd(max_nodes_per_axis)
    spacing = max(diameter_m, height_m) / (max_nodes_per_axis - 1)
    if patch is None:
        layers = _odd_nodes(height_m, spacing, max_nodes_per_axis)
    else:
        layers = _largest_odd(max_nodes_per_axis)
    u, v, w = np.meshgrid(_levels(across), _levels(across), _height_levels(height_m, layers, patch), indexing="ij")
    x, y = _disc(u, v)
    radius = diameter_m / 2
    nodes = np.stack([x * radius, y * radius, w], axis=-1).reshape(-1, 3)
    return TetMesh(nodes, _orient(nodes, grid_tetras((across, across, layers))))


def sphere_mesh(diameter_m: float, max_nodes_per_axis: int = MAX_NODES_PER_AXIS) -> TetMesh:
    """Ball (m): a cube grid mapped onto the ball, resting on z = 0."""
    count = _largest_odd(max_nodes_per_axis)
    counts = (count, count, count)
    u, v, w = np.meshgrid(*(_levels(n) for n in counts), indexing="ij")
    u2, v2, w2 = u**2, v**2, w**2
    x = u * np.sqrt(1 - v2 / 2 - w2 / 2 + v2 * w2 / 3)
    y = v * np.sqrt(1 - w2 / 2 - u2 / 2 + w2 * u2 / 3)
    z = w * np.sqrt(1 - u2 / 2 - v2 / 2 + u2 * v2 / 3)
    radius = diameter_m / 2
    nodes = np.stack([x * radius, y * radius, (z + 1) * radius], axis=-1).reshape(-1, 3)
    return TetMesh(nodes, _orient(nodes, grid_tetras(counts)))


def _snap_angles(angles: np.ndarray, targets: Sequence[float], min_gap_fraction: float = 0.25) -> np.ndarray:
    """`snap_levels` for a periodic ring of angles (rad); the four axis directions stay."""
    angles = np.array(angles, dtype=float)
    count = len(angles)
    spacing = 2 * math.pi / count
    fixed = {0, count // 4, count // 2, 3 * count // 4}
    for target in np.mod(targets, 2 * math.pi):
        distance = np.abs(np.angle(np.exp(1j * (angles - target))))
        order = [i for i in np.argsort(distance, kind="stable") if i not in fixed]
        index = order[0]
        before = angles[index - 1] - angles[index]
        after = angles[(index + 1) % count] - angles[index]
        offset = float(np.angle(np.exp(1j * (target - angles[index]))))
        before, after = np.angle(np.exp(1j * before)), np.angle(np.exp(1j * after))
        if before + min_gap_fraction * spacing <= offset <= after - min_gap_fraction * spacing:
            angles[index] = angles[index] + offset
    return angles


def tube_mesh(
    outer_diameter_m: float,
    inner_diameter_m: float,
    height_m: float,
    max_nodes_per_axis: int = MAX_NODES_PER_AXIS,
    angular_nodes: int = TUBE_ANGULAR_NODES,
    patch: GripPatch | None = None,
) -> TetMesh:
    """Tube (m): a polar grid of ``angular_nodes`` angles, radial layers and height layers.

    A ``patch`` moves the angles next to 0 and pi (the x axis) to where the outer
    surface meets the pad's edges, ``asin(across / (2 r))``, and puts node layers on its
    vertical edges.
    """
    if angular_nodes % 4 != 0 or angular_nodes < 8:
        raise ValueError(f"angular_nodes = {angular_nodes}: must be a multiple of 4, at least 8")
    outer, inner = outer_diameter_m / 2, inner_diameter_m / 2
    spacing = max(outer_diameter_m, height_m) / (max_nodes_per_axis - 1)
    radial = max(2, min(round((outer - inner) / spacing) + 1, max_nodes_per_axis))
    layers = _odd_nodes(height_m, spacing, max_nodes_per_axis) if patch is None else _largest_odd(max_nodes_per_axis)
    angles = np.arange(angular_nodes) * 2 * math.pi / angular_nodes
    if patch is not None and patch.across_m / 2 < outer:
        edge = math.asin(patch.across_m / 2 / outer)
        angles = _snap_angles(angles, (edge, -edge, math.pi - edge, math.pi + edge))
    angle, radius, level = np.meshgrid(
        angles,
        np.linspace(inner, outer, radial),
        _height_levels(height_m, layers, patch),
        indexing="ij",
    )
    nodes = np.stack([radius * np.cos(angle), radius * np.sin(angle), level], axis=-1).reshape(-1, 3)
    return TetMesh(nodes, _orient(nodes, grid_tetras((angular_nodes, radial, layers), periodic_axis=0)))


def mesh_for(
    spec: ShapeSpec, max_nodes_per_axis: int = MAX_NODES_PER_AXIS, patch: GripPatch | None = None
) -> TetMesh:
    """The tetrahedral mesh of a catalog object, object frame (m).

    Parameters
    ----------
    spec : ShapeSpec
        ``shape`` (box | cylinder | sphere | tube) and ``size_mm`` as in the catalog.
    max_nodes_per_axis : int
        Grid resolution (>= 3).
    patch : GripPatch or None
        Fingertip pads squeezing along x at mid-height: node rows are placed on the
        pads' edges so that every object is grasped by whole rows (box, cylinder, tube;
        the sphere's uniform grid already puts 3 x 3 nodes inside a 35 mm pad).

    Raises
    ------
    ValueError
        For an unknown shape or a resolution below 3.
    """
    if max_nodes_per_axis < 3:
        raise ValueError(f"max_nodes_per_axis = {max_nodes_per_axis}: must be >= 3")
    size = [value / 1000.0 for value in spec.size_mm]
    shape = Shape(spec.shape)
    if shape is Shape.BOX:
        return box_mesh(size, max_nodes_per_axis, patch)
    if shape is Shape.CYLINDER:
        return cylinder_mesh(size[0], size[1], max_nodes_per_axis, patch)
    if shape is Shape.SPHERE:
        return sphere_mesh(size[0], max_nodes_per_axis)
    return tube_mesh(size[0], size[1], size[2], max_nodes_per_axis, patch=patch)


def vtk_text(mesh: TetMesh, title: str = "tetrahedral mesh") -> str:
    """The mesh as a legacy ASCII VTK unstructured grid (VTK_TETRA cells, type 10)."""
    lines = ["# vtk DataFile Version 2.0", title.replace("\n", " ")[:255], "ASCII", "DATASET UNSTRUCTURED_GRID"]
    lines.append(f"POINTS {len(mesh.nodes)} double")
    lines.extend(f"{x:.17g} {y:.17g} {z:.17g}" for x, y, z in mesh.nodes)
    lines.append(f"CELLS {len(mesh.tetras)} {5 * len(mesh.tetras)}")
    lines.extend(f"4 {a} {b} {c} {d}" for a, b, c, d in mesh.tetras)
    lines.append(f"CELL_TYPES {len(mesh.tetras)}")
    lines.extend("10" for _ in mesh.tetras)
    return "\n".join(lines) + "\n"


def write_vtk(mesh: TetMesh, path: str | Path, title: str = "tetrahedral mesh") -> Path:
    """Write `vtk_text` of the mesh to ``path``; returns the path."""
    path = Path(path)
    path.write_text(vtk_text(mesh, title), encoding="ascii")
    return path
