"""The ground-truth dirt field on the table: a grid of dirt mass, removed under the tool.

Pure numpy: the world passes the held object's footprint (`bootstrap.geometry.Footprint`,
from its pose, geometry and penetration), its normal force and sliding speed; nothing
here imports PyBullet.  The robot never reads this field: the head camera sees it only
as pixels and the haptic estimator infers it from forces.  For contrast, robosuite's Wipe
task deletes visual markers by tool geometry alone; here removal depends on pressure,
sliding speed and material, so force (amplitude), coverage (pattern size), footprint
(shape) and material all decide the effect.

Removal law per cell under the footprint, per control step dt::

    m <- m * exp(-eta * max(0, p - p_min) / p_ref * v * dt / l)

with p = F_n / A the mean contact pressure, v the footprint's sliding speed,
eta the object's cleaning efficacy and l the sliding length that removes 1/e of the
dirt at the reference pressure with eta = 1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bootstrap.geometry import CELL_M, Footprint, footprint_mask
from bootstrap.surfaces import VISIBLE_MASS



@dataclass(frozen=True)
class DirtParameters:
    """Constants of the removal law (SI units)."""

    reference_pressure_pa: float = 4600.0  # 25 N over the reference sponge's 90 x 60 mm face
    threshold_pressure_pa: float = 300.0  # below this, the tool glides over the sand
    removal_length_m: float = 0.06
    visible_mass: float = VISIBLE_MASS


def removal_factor(
    pressure_pa: float, speed_m_s: float, dt_s: float, efficacy: float, params: DirtParameters
) -> float:
    """Multiplicative factor (0, 1] applied to the dirt under the footprint for one step."""
    excess = max(0.0, pressure_pa - params.threshold_pressure_pa) / params.reference_pressure_pa
    return float(np.exp(-efficacy * excess * speed_m_s * dt_s / params.removal_length_m))


def initial_patch(
    rng: np.random.Generator, shape: tuple[int, int], centre_cell: tuple[float, float], radii_cells: tuple[float, float]
) -> np.ndarray:
    """A blob of pink sand (ny, nx): mass 0.75-1 inside an irregular ellipse, 0 outside.

    The boundary radius is modulated by a few random harmonics so that the patch is
    not its own bounding box, as a poured heap of sand is not.
    """
    ny, nx = shape
    yy, xx = np.mgrid[0:ny, 0:nx].astype(float)
    u = (xx - centre_cell[0]) / radii_cells[0]
    v = (yy - centre_cell[1]) / radii_cells[1]
    angle = np.arctan2(v, u)
    radius = np.hypot(u, v)
    boundary = np.ones_like(angle)
    for harmonic in (2, 3, 5):
        boundary += rng.uniform(0.03, 0.08) * np.cos(harmonic * angle + rng.uniform(0, 2 * np.pi))
    mass = rng.uniform(0.75, 1.0, size=shape)
    return np.where(radius <= boundary, mass, 0.0)


class DirtField:
    """Dirt mass per 2 mm cell over a rectangle of the table top (world x-y, m)."""

    def __init__(
        self,
        origin_xy: tuple[float, float],
        size_xy_m: tuple[float, float],
        rng: np.random.Generator,
        patch_centre_xy: tuple[float, float],
        patch_radii_m: tuple[float, float],
        params: DirtParameters = DirtParameters(),
    ) -> None:
        self.params = params
        self.origin = np.asarray(origin_xy, dtype=float)
        nx = int(round(size_xy_m[0] / CELL_M))
        ny = int(round(size_xy_m[1] / CELL_M))
        self.cell_x = self.origin[0] + (np.arange(nx) + 0.5) * CELL_M
        self.cell_y = self.origin[1] + (np.arange(ny) + 0.5) * CELL_M
        centre_cell = ((patch_centre_xy[0] - origin_xy[0]) / CELL_M - 0.5, (patch_centre_xy[1] - origin_xy[1]) / CELL_M - 0.5)
        radii = (patch_radii_m[0] / CELL_M, patch_radii_m[1] / CELL_M)
        self.mass = initial_patch(rng, (ny, nx), centre_cell, radii)
        self.initial_mass = self.mass.copy()
        rows, cols = np.nonzero(self.initial_mass > params.visible_mass)
        # Bounding box of the initial patch, cell index ranges [lo, hi).
        self.box_rows = (int(rows.min()), int(rows.max()) + 1)
        self.box_cols = (int(cols.min()), int(cols.max()) + 1)
        self._stencils: dict[tuple, np.ndarray] = {}

    def dirt_level(self) -> float:
        """Fraction of the initial patch's bounding box that is still visibly dirty."""
        box = self.mass[self.box_rows[0] : self.box_rows[1], self.box_cols[0] : self.box_cols[1]]
        return float(np.count_nonzero(box > self.params.visible_mass) / box.size)

    def wipe(self, footprint: Footprint, normal_force_n: float, speed_m_s: float, dt_s: float, efficacy: float) -> None:
        """Remove dirt under ``footprint`` for one control step (see the module's law)."""
        area = footprint.area_m2
        if normal_force_n <= 0.0 or area <= 0.0:
            return
        factor = removal_factor(normal_force_n / area, speed_m_s, dt_s, efficacy, self.params)
        if factor >= 1.0:
            return
        stencil = self._stencil(footprint)
        half = stencil.shape[0] // 2
        # The footprint is placed on the cell grid at its centre's cell (2 mm resolution).
        col = int(np.floor((footprint.centre_xy[0] - self.origin[0]) / CELL_M))
        row = int(np.floor((footprint.centre_xy[1] - self.origin[1]) / CELL_M))
        r0, c0 = row - half, col - half
        r1, c1 = r0 + stencil.shape[0], c0 + stencil.shape[1]
        rows, cols = self.mass.shape
        if r1 <= 0 or c1 <= 0 or r0 >= rows or c0 >= cols:
            return
        sr0, sc0 = max(0, -r0), max(0, -c0)
        sr1 = stencil.shape[0] - max(0, r1 - rows)
        sc1 = stencil.shape[1] - max(0, c1 - cols)
        window = self.mass[max(r0, 0) : min(r1, rows), max(c0, 0) : min(c1, cols)]
        np.multiply(window, factor, out=window, where=stencil[sr0:sr1, sc0:sc1])

    def _stencil(self, footprint: Footprint) -> np.ndarray:
        """Cached mask (2n+1, 2n+1) of the footprint centred on a cell.

        Keyed by the exact dimensions: callers quantise varying ones (the sphere's
        contact radius) so that the cache stays small.
        """
        key = (
            footprint.kind,
            footprint.half_x_m,
            footprint.half_y_m,
            footprint.radius_m,
            footprint.inner_radius_m,
            footprint.yaw_rad,
        )
        stencil = self._stencils.get(key)
        if stencil is None:
            n = int(np.ceil(footprint.reach_m / CELL_M)) + 1
            offsets = np.arange(-n, n + 1) * CELL_M
            centred = Footprint(
                footprint.kind, (0.0, 0.0), footprint.yaw_rad, footprint.half_x_m,
                footprint.half_y_m, footprint.radius_m, footprint.inner_radius_m,
            )
            stencil = footprint_mask(centred, offsets, offsets)
            self._stencils[key] = stencil
        return stencil
