"""Contact compliance of a held object pressed on the table, from its catalog material.

The held object is a rigid body in the wiping simulation (its deformation is
simulated as a real soft body only in the softness probe); its compliance enters
through PyBullet's soft contact (``changeDynamics(contactStiffness, contactDamping)``).

Derivation of the stiffness, pressing along the object's height h:

* A flat-bottomed object (box, cylinder, tube) is a compressed column of its footprint
  area A: stress E * strain, so F = E * A * (dh / h) and k_object = E * A / h.
* A sphere of radius R on a flat table is a Hertz contact, F = 4/3 E* sqrt(R) d^1.5
  with E* = E / (1 - nu^2), which is stiffening.  We linearise it at the nominal
  wiping force f0 = 25 N: d0 = (3 f0 / (4 E* sqrt(R)))^(2/3) and k = dF/dd = 2 E* sqrt(R d0).
* The column is linear only at moderate strain: a foam densifies, a hollow bottle's
  wall folds and stiffens, and no object compresses by more than its height.  So the
  stiffness is at least f0 / (MAX_NOMINAL_STRAIN h): at the nominal force no object
  compresses by more than 40 % of its height.  This matters for hollow objects that
  the probe finds laterally soft (the plastic bottle's effective modulus gives 254 N/m,
  which would need 10 cm of compression for 25 N on an 87 mm bottle); solid foams and
  sponges are unaffected.
* The object is held by ARMAR's pneumatic hand, whose grasp is itself compliant.  It
  acts in series, k = 1 / (1/k_object + 1/k_grip), and bounds the stiffness of hard
  objects (a metal can is not infinitely stiff in the hand).  k_grip is a world setting.

PyBullet applies contact stiffness per contact point (measured here: a box on a plane
keeps 4 points and pushes back with 4 * k * depth), so the per-point value is the total
divided by the number of points Bullet keeps for the shape (`contact_points_per_body`).
The damping is chosen for a damping ratio zeta against the arm's effective mass at the
tool, c = 2 zeta sqrt(k m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence

from bootstrap.shapes import Shape

NOMINAL_FORCE_N = 25.0
MAX_NOMINAL_STRAIN = 0.4


class MaterialSpec(Protocol):
    """What this module needs of a catalog object (see `bootstrap.catalog.ObjectSpec`)."""

    shape: Shape
    size_mm: Sequence[float]
    youngs_modulus_pa: float
    poisson_ratio: float
    height_m: float
    footprint_area_m2: float
    radius_m: float


@dataclass(frozen=True)
class ContactCompliance:
    """Total contact stiffness (N/m) and damping (N s/m) of the held object on the table."""

    stiffness_n_m: float
    damping_n_s_m: float
    object_stiffness_n_m: float


def object_stiffness(spec: MaterialSpec) -> float:
    """Stiffness (N/m) of the object alone, pressed along its height (see module docstring)."""
    youngs = spec.youngs_modulus_pa
    if spec.shape.point_contact:
        radius = spec.radius_m
        effective = youngs / (1.0 - spec.poisson_ratio**2)
        depth = (3.0 * NOMINAL_FORCE_N / (4.0 * effective * math.sqrt(radius))) ** (2.0 / 3.0)
        return 2.0 * effective * math.sqrt(radius * depth)
    area, height = spec.footprint_area_m2, spec.height_m
    return max(youngs * area / height, NOMINAL_FORCE_N / (MAX_NOMINAL_STRAIN * height))


def contact_compliance(
    spec: MaterialSpec, grip_stiffness_n_m: float, effective_mass_kg: float, damping_ratio: float
) -> ContactCompliance:
    """Series stiffness of object and grasp, and its damping (see module docstring)."""
    k_object = object_stiffness(spec)
    k_total = 1.0 / (1.0 / k_object + 1.0 / grip_stiffness_n_m)
    damping = 2.0 * damping_ratio * math.sqrt(k_total * effective_mass_kg)
    return ContactCompliance(k_total, damping, k_object)
