"""What a contact sample does to the particles under the tool: absorb, collect, skim.

haptic-effect-inference Sec. III (the effect model of [8]) and Sec. IV (re-executing
the recorded motion).  The tool's footprint (`bootstrap.geometry.Footprint`: its kind,
size and yaw; its centre is ignored) is placed on the TCP's x-y at every sample that
acts; which particles lie under it is decided by `bootstrap.geometry.points_in_footprint`
alone, so the estimator and the ground-truth dirt field share one geometry.

* absorb (a sponge taking up liquid): every active particle under a footprint becomes
  inactive.  The order of the samples does not matter, so all of them are done at once
  with a k-d tree of the footprint centres (scipy's cKDTree): a particle is covered
  when its nearest centre, in the footprint's own metric (Euclidean for a disk,
  Chebyshev in the box's frame scaled by its half sizes), is within 1 footprint;
  particles are binned in cells first and a cell that lies wholly inside or outside
  is decided at once (triangle inequality), the others particle by particle, confirmed
  by `points_in_footprint`.  An annulus is covered when some centre lies between its
  radii: the nearest centre, then centres a ring's width along the path, then an
  exact count (`absorbed`).  The result equals testing every footprint in turn.
* collect (pushing crumbs to a goal): every active particle under the footprint is
  moved along the tool's direction of motion to the footprint's leading edge (the exit
  of the ray from the particle along the motion), so pushed particles gather at the
  tool's front and travel with it.  An annulus pushes with its outer rim.
* skim (wiping water off a pane): as collect, and a particle pushed out of the
  surface region falls off (becomes inactive).

Collect and skim are sequential in time, but particles do not interact and a particle
only moves while it is under a footprint, after which it lies on that footprint's edge.
So only the particles under some footprint at their starting place (found as for
absorb) ever move; the samples are then processed in time order in short runs, each
touching only the particles inside its own bounding box, in a loop compiled with numba
(`_push_kernel`).  The cost is that of the particles under the footprint at each
sample, which grows with the pile a collect pushes along (bench/haptic.py).
"""

from __future__ import annotations

import functools
import math
from enum import Enum
from typing import Sequence

import numpy as np
from scipy.signal import fftconvolve
from scipy.spatial import cKDTree

from bootstrap.geometry import CELL_M, Footprint, FootprintKind, footprint_mask, points_in_footprint

_KERNEL_KINDS = tuple(FootprintKind)
"""Footprint kinds by the integer `_push_kernel` knows them as (0 box, 1 disk, 2 annulus)."""
PUSH_RUN = 8
"""Samples per run in `push`: its bounding box selects the particles it may move."""
RUNS_PER_SCAN = 16
"""Runs per scan of all particles in `push`: that scan's box preselects the runs' particles."""
ANNULUS_WALK_M = np.array([1.0, 0.7, 1.3, 0.45])
"""Path lengths, in ring mid radii, tried from the nearest centre of a particle in an annulus's hole."""
COVER_CELL = 0.25
"""Cell size in `absorbed`, in units of the footprint's size (its unit-ball frame)."""
MIN_MOTION_M = 1e-9
"""A TCP step shorter than this has no direction: the sample pushes nothing."""


class Task(str, Enum):
    """The semantic goal of the wiping motion (Sec. III): what contact does to the medium."""

    ABSORB = "absorb"
    COLLECT = "collect"
    SKIM = "skim"


def check_footprint(footprint: Footprint) -> None:
    """Raise ValueError unless ``footprint`` is a box, disk or annulus of positive size."""
    if footprint.kind is FootprintKind.BOX and not (footprint.half_x_m > 0.0 and footprint.half_y_m > 0.0):
        raise ValueError(f"box footprint half sizes {footprint.half_x_m}, {footprint.half_y_m}: must be > 0")
    if footprint.kind is not FootprintKind.BOX and not footprint.radius_m > 0.0:
        raise ValueError(f"{footprint.kind} footprint radius {footprint.radius_m}: must be > 0")
    if footprint.kind is FootprintKind.ANNULUS and not 0.0 <= footprint.inner_radius_m < footprint.radius_m:
        raise ValueError(
            f"annulus inner radius {footprint.inner_radius_m}: must be >= 0 and < radius {footprint.radius_m}"
        )


def centred(footprint: Footprint) -> Footprint:
    """The same footprint centred on the origin (for offsets from a TCP sample)."""
    return Footprint(
        footprint.kind, (0.0, 0.0), footprint.yaw_rad, footprint.half_x_m, footprint.half_y_m,
        footprint.radius_m, footprint.inner_radius_m,
    )


def motion_directions(xy_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Unit direction of the tool's motion at each sample (T, 2), world x-y.

    The step from the previous valid sample (the first valid one takes the step to the
    next); zero where the step is shorter than `MIN_MOTION_M` and on invalid rows.
    ``xy_m`` (T, 2) m, ``valid`` (T,) bool.
    """
    directions = np.zeros((len(valid), 2))
    index = np.flatnonzero(valid)
    if len(index) < 2:
        return directions
    steps = np.diff(xy_m[index], axis=0)
    steps = np.vstack([steps[:1], steps])
    length = np.linalg.norm(steps, axis=1)
    moving = length > MIN_MOTION_M
    steps[moving] /= length[moving, None]
    steps[~moving] = 0.0
    directions[index] = steps
    return directions


def _unit_ball_frame(footprint: Footprint) -> tuple[np.ndarray, float]:
    """Linear map (2, 2) (row vectors, ``offset @ map``) and Minkowski p in which the footprint is the unit ball.

    Box: its own frame scaled by its half sizes, Chebyshev norm (p = inf); disk and
    annulus: scaled by the outer radius, Euclidean norm.
    """
    if footprint.kind is FootprintKind.BOX:
        c, s = np.cos(footprint.yaw_rad), np.sin(footprint.yaw_rad)
        hx, hy = footprint.half_x_m, footprint.half_y_m
        return np.array([[c / hx, -s / hy], [s / hx, c / hy]]), np.inf
    return np.eye(2) / footprint.radius_m, 2.0


def absorbed(positions_m: np.ndarray, centres_m: np.ndarray, footprint: Footprint) -> np.ndarray:
    """(N,) bool: particle (N, 2) under the footprint placed at any of the centres (M, 2), m.

    In the footprint's unit-ball frame (`_unit_ball_frame`) a particle is covered iff
    its nearest centre lies within distance 1.  Particles are binned in cells of
    `COVER_CELL` units first: by the triangle inequality a cell whose centre is nearer
    than ``1 - h`` to a centre (h: the cell's half diagonal in the norm) is covered whole,
    one farther than ``1 + h`` not at all, and only the particles of the cells between
    are looked up one by one (and confirmed by `points_in_footprint`).
    """
    hit = np.zeros(len(positions_m), dtype=bool)
    if len(positions_m) == 0 or len(centres_m) == 0:
        return hit
    if footprint.kind is FootprintKind.ANNULUS and footprint.inner_radius_m > 0.0:
        return _in_annuli(positions_m, centres_m, footprint)
    frame, norm = _unit_ball_frame(footprint)
    points, tree = positions_m @ frame, cKDTree(centres_m @ frame)
    half = COVER_CELL / 2.0 if norm == np.inf else COVER_CELL / np.sqrt(2.0)
    cell_centre, cell_of = _cells(points, COVER_CELL)
    distance, _ = tree.query(cell_centre, k=1, p=norm, distance_upper_bound=1.0 + half + 1e-9)
    whole = distance + half < 1.0 - 1e-9
    between = ~whole & (distance - half <= 1.0 + 1e-9)
    hit[whole[cell_of]] = True
    lookup = np.flatnonzero(between[cell_of])
    distance, nearest = tree.query(points[lookup], k=1, p=norm, distance_upper_bound=1.0 + 1e-9)
    candidate = lookup[np.isfinite(distance)]
    offset = positions_m[candidate] - centres_m[nearest[np.isfinite(distance)]]
    hit[candidate] = points_in_footprint(centred(footprint), offset[:, 0], offset[:, 1])
    return hit


def exposure(positions_m: np.ndarray, centres_m: np.ndarray, weights: np.ndarray, footprint: Footprint) -> np.ndarray:
    """(N,) sum of ``weights`` (M,) over the footprints placed at ``centres_m`` (M, 2) that cover each particle.

    For the per-grain absorb (`bootstrap.haptic.estimator`): the weights are the
    samples' -log(1 - P(effect)), so exp(-exposure) is a particle's chance to survive
    every sample that touched it.  On the dirt field's 2 mm cell grid: the weights are
    summed per cell of the footprint centres, convolved (FFT, scipy) with the
    footprint's cell mask (`bootstrap.geometry.footprint_mask`), and read at each
    particle's cell.  Exact up to the cell size and to rounding, and the cost depends on
    the area the path covers, not on the number of samples or particles.
    """
    total = np.zeros(len(positions_m))
    if len(positions_m) == 0 or len(centres_m) == 0:
        return total
    n = int(np.ceil(footprint.reach_m / CELL_M)) + 1
    offsets = np.arange(-n, n + 1) * CELL_M
    stencil = footprint_mask(centred(footprint), offsets, offsets).astype(float)
    origin = centres_m.min(axis=0) - (n + 1) * CELL_M
    centre_cells = np.floor((centres_m - origin) / CELL_M).astype(np.int64)
    rows, cols = centre_cells.max(axis=0)[::-1] + n + 2
    per_cell = np.bincount(centre_cells[:, 1] * cols + centre_cells[:, 0], weights=weights, minlength=rows * cols)
    field = fftconvolve(per_cell.reshape(rows, cols), stencil, mode="same")
    cells = np.floor((positions_m - origin) / CELL_M).astype(np.int64)
    inside = (cells >= 0).all(axis=1) & (cells[:, 0] < cols) & (cells[:, 1] < rows)
    total[inside] = np.maximum(field[cells[inside, 1], cells[inside, 0]], 0.0)
    return total


def _cells(points: np.ndarray, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Bin points (N, 2) in square cells of ``size``: the occupied cells' centres (K, 2) and each point's cell (N,)."""
    cells = np.floor(points / size).astype(np.int64)
    cells -= cells.min(axis=0)
    key = cells[:, 0] * (cells[:, 1].max() + 1) + cells[:, 1]
    unique_key, cell_of = np.unique(key, return_inverse=True)
    first = np.zeros(len(unique_key), dtype=np.int64)
    first[cell_of] = np.arange(len(key))  # any point of each cell, to place the cell
    return (np.floor(points[first] / size) + 0.5) * size, cell_of


def _ring_hit(
    points: np.ndarray, centres_m: np.ndarray, tree: cKDTree, path_m: np.ndarray, ring: Footprint, count: bool
) -> np.ndarray:
    """(K,) bool: some centre lies in the annulus ``ring`` (centred) placed around each point.

    The nearest centre first, then centres about the ring's mid radius earlier or later
    along the path (`ANNULUS_WALK_M`), all tested with `points_in_footprint`; with
    ``count`` the points still open are decided exactly by counting the centres within
    the outer radius and within the hole.
    """
    inner, outer = ring.inner_radius_m, ring.radius_m
    hit = np.zeros(len(points), dtype=bool)
    distance, nearest = tree.query(points, k=1, distance_upper_bound=outer * (1.0 + 1e-9))
    near = np.flatnonzero(np.isfinite(distance))
    offset = points[near] - centres_m[nearest[near]]
    hit[near] = points_in_footprint(ring, offset[:, 0], offset[:, 1])
    in_hole = near[distance[near] < inner]
    for reach in ANNULUS_WALK_M * (inner + outer) / 2.0:
        for sign in (1.0, -1.0):
            pending = in_hole[~hit[in_hole]]
            if len(pending) == 0:
                break
            other = np.searchsorted(path_m, path_m[nearest[pending]] + sign * reach).clip(0, len(centres_m) - 1)
            offset = points[pending] - centres_m[other]
            hit[pending] = points_in_footprint(ring, offset[:, 0], offset[:, 1])
    pending = in_hole[~hit[in_hole]]
    if count and len(pending):
        within = tree.query_ball_point(points[pending], r=outer, return_length=True)
        in_holes = tree.query_ball_point(points[pending], r=np.nextafter(inner, 0.0), return_length=True)
        hit[pending] = within > in_holes
    return hit


def _in_annuli(positions_m: np.ndarray, centres_m: np.ndarray, footprint: Footprint) -> np.ndarray:
    """(N,) bool: some centre (M, 2), in time order, lies between the annulus's radii from the particle.

    Per cell first: a cell (half diagonal h) is covered whole when a centre lies in the
    ring narrowed by h on both sides around its middle (triangle inequality); the
    particles of the other cells are tested one by one (`_ring_hit`, exact).
    """
    tree = cKDTree(centres_m)
    path_m = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(centres_m, axis=0), axis=1))])
    inner, outer = footprint.inner_radius_m, footprint.radius_m
    size = (outer - inner) / 4.0
    half = size / np.sqrt(2.0)
    cell_centre, cell_of = _cells(positions_m, size)
    narrowed = Footprint("annulus", (0.0, 0.0), 0.0, radius_m=outer - half, inner_radius_m=inner + half)
    hit = _ring_hit(cell_centre, centres_m, tree, path_m, narrowed, count=False)[cell_of]
    rest = np.flatnonzero(~hit)
    hit[rest] = _ring_hit(positions_m[rest], centres_m, tree, path_m, centred(footprint), count=True)
    return hit


def exit_distance(footprint: Footprint, dx: np.ndarray, dy: np.ndarray, ux: float, uy: float) -> np.ndarray:
    """Distance (m) from points inside a centred footprint (offsets (K,), m) to its edge along (ux, uy).

    (ux, uy) is a unit vector.  Box: the nearer of the exits through its two pairs of
    sides, in its own frame; disk and annulus: the exit through the outer circle.
    Meaningless for points outside the footprint (callers mask them).
    """
    if footprint.kind is FootprintKind.BOX:
        if footprint.yaw_rad != 0.0:
            c, s = np.cos(footprint.yaw_rad), np.sin(footprint.yaw_rad)
            dx, dy = c * dx + s * dy, -s * dx + c * dy
            ux, uy = c * ux + s * uy, -s * ux + c * uy
        exit_u = (math.copysign(footprint.half_x_m, ux) - dx) / ux if abs(ux) > 1e-12 else None
        exit_v = (math.copysign(footprint.half_y_m, uy) - dy) / uy if abs(uy) > 1e-12 else None
        if exit_u is None:
            return exit_v
        return exit_u if exit_v is None else np.minimum(exit_u, exit_v)
    along = dx * ux + dy * uy
    return np.sqrt(np.maximum(along * along - (dx * dx + dy * dy - footprint.radius_m**2), 0.0)) - along


def push(
    positions_m: np.ndarray,
    active: np.ndarray,
    centres_m: np.ndarray,
    directions: np.ndarray,
    footprint: Footprint,
    region: Sequence[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Collect (``region`` None) or skim: push particles to the leading edge, in sample order.

    Parameters
    ----------
    positions_m : (N, 2) particle x-y (m); active : (N,) bool.
    centres_m : (M, 2) footprint centres of the acting samples, in time order (m).
    directions : (M, 2) unit directions of the tool's motion at those samples (zero
        rows push nothing).
    footprint : the tool's footprint (centre ignored).
    region : skim only: (x_min, y_min, x_max, y_max) of the surface (m); a particle
        pushed out of it becomes inactive.

    Returns new (positions (N, 2), active (N,)); the inputs are not changed.

    Works in the footprint's own frame (rotated by its yaw), where a box is
    axis-aligned, so that a run's bounding box grown by the footprint's half sizes
    bounds all its footprints, and the surface region is a box yawed the other way.
    """
    positions = np.array(positions_m, dtype=float)
    active = np.array(active, dtype=bool)
    moving = np.linalg.norm(directions, axis=1) > 0.0
    centres_m, directions = centres_m[moving], directions[moving]
    if len(centres_m) == 0 or not active.any():
        return positions, active
    # Only particles under some footprint at their starting place ever move (see the module).
    candidates = np.flatnonzero(active)
    touched = candidates[absorbed(positions[candidates], centres_m, footprint)]
    if len(touched) == 0:
        return positions, active
    c, s = math.cos(footprint.yaw_rad), math.sin(footprint.yaw_rad)
    to_tool = np.array([[c, -s], [s, c]])  # row vectors: world @ to_tool = footprint frame
    xy = positions[touched] @ to_tool
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    alive = np.ones(len(touched), dtype=bool)
    moved = np.zeros(len(touched), dtype=bool)
    centres, steps = centres_m @ to_tool, directions @ to_tool
    shape = np.array([
        _KERNEL_KINDS.index(footprint.kind), footprint.half_x_m, footprint.half_y_m,
        footprint.radius_m, footprint.inner_radius_m,
    ])
    surface = np.full(6, np.nan)  # collect: no surface
    if region is not None:
        # The surface's box in the footprint's frame: centre, cos and sin of its yaw, half sizes.
        x0, y0, x1, y1 = (float(v) for v in region)
        middle = np.array([(x0 + x1) / 2.0, (y0 + y1) / 2.0]) @ to_tool
        surface = np.array([middle[0], middle[1], math.cos(-footprint.yaw_rad), math.sin(-footprint.yaw_rad), (x1 - x0) / 2.0, (y1 - y0) / 2.0])
    _push_kernel()(x, y, alive, moved, centres, steps, shape, surface, PUSH_RUN)
    changed = touched[moved]
    positions[changed] = np.column_stack([x[moved], y[moved]]) @ to_tool.T
    active[touched] = alive
    return positions, active


@functools.cache
def _push_kernel():
    """`push`'s time loop, compiled with numba (imported here: only collect and skim need it).

    The loop is sequential in the samples and touches the few particles under each
    footprint (why compiled: docs/decisions.md, "Haptic estimator").  It repeats
    `points_in_footprint` and `exit_distance` for scalars in the footprint's frame
    (zero yaw), operation for operation, so the result is bit for bit theirs (tested
    against the every-sample-every-particle loop written with them).
    """
    import numba

    @numba.njit(cache=True, nogil=True)
    def _in_box(centres, reach_x, reach_y, x, y, alive, among, count, out):
        """Write to ``out`` the alive particles of ``among[:count]`` in the centres' box grown by the reach; return how many."""
        low_x, low_y = centres[:, 0].min() - reach_x, centres[:, 1].min() - reach_y
        high_x, high_y = centres[:, 0].max() + reach_x, centres[:, 1].max() + reach_y
        found = 0
        for n in range(count):
            i = among[n]
            if alive[i] and low_x <= x[i] <= high_x and low_y <= y[i] <= high_y:
                out[found] = i
                found += 1
        return found

    @numba.njit(cache=True, nogil=True)
    def kernel(x, y, alive, moved, centres, steps, shape, surface, run_length):
        kind, hx, hy, radius, inner = int(shape[0]), shape[1], shape[2], shape[3], shape[4]
        r2, inner2 = radius**2, inner**2
        reach_x, reach_y = (hx, hy) if kind == 0 else (radius, radius)
        reach_x *= 1.0 + 1e-9
        reach_y *= 1.0 + 1e-9
        skim = not np.isnan(surface[0])
        sc, ss = surface[2], surface[3]
        wide = np.empty(len(x), dtype=np.int64)
        near = np.empty(len(x), dtype=np.int64)
        # Two levels of runs: the particles in a long run's box, then in each short run's box among them.
        for outer in range(0, len(centres), run_length * RUNS_PER_SCAN):
            outer_stop = min(outer + run_length * RUNS_PER_SCAN, len(centres))
            wide_count = _in_box(centres[outer:outer_stop], reach_x, reach_y, x, y, alive, np.arange(len(x)), len(x), wide)
            for start in range(outer, outer_stop, run_length):
                stop = min(start + run_length, outer_stop)
                count = _in_box(centres[start:stop], reach_x, reach_y, x, y, alive, wide, wide_count, near)
                for k in range(start, stop):
                    cx, cy, ux, uy = centres[k, 0], centres[k, 1], steps[k, 0], steps[k, 1]
                    for n in range(count):
                        i = near[n]
                        if skim and not alive[i]:
                            continue
                        dx, dy = x[i] - cx, y[i] - cy
                        if kind == 0:
                            if not (abs(dx) <= hx and abs(dy) <= hy):
                                continue
                            exit_u = (np.copysign(hx, ux) - dx) / ux if abs(ux) > 1e-12 else np.inf
                            exit_v = (np.copysign(hy, uy) - dy) / uy if abs(uy) > 1e-12 else np.inf
                            step = min(exit_u, exit_v)
                        else:
                            d2 = dx * dx + dy * dy
                            if not (d2 <= r2 and (kind == 1 or d2 >= inner2)):
                                continue
                            along = dx * ux + dy * uy
                            step = np.sqrt(max(along * along - (d2 - r2), 0.0)) - along
                        x[i] += step * ux
                        y[i] += step * uy
                        moved[i] = True
                        if skim:
                            du, dv = x[i] - surface[0], y[i] - surface[1]
                            u, v = sc * du + ss * dv, -ss * du + sc * dv
                            alive[i] = abs(u) <= surface[4] and abs(v) <= surface[5]

    return kernel
