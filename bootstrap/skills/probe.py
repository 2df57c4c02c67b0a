"""Softness and height probe, learn-to-wipe Sec. IV-B.

The robot explores an object before wiping with it: it touches the object's top with
the palm (height h) and grasps it from the side between fingertip pads, first with a
low and then with a high grip force; after the fingers have stopped moving each time it
reads the distance between the fingertips, and the difference of the two distances is
the object's softness s (m, as in the paper's Table I).  The object is represented by
``(s, h)``.

The object here is a real deformable body, a PyBullet FEM soft body made from the
catalog's geometry, Young's modulus and Poisson ratio (`bootstrap.sim.softbody_probe`):
softness is what the simulated fingertips measure, never a stored value.  The squeeze
runs along the object's x axis, the catalog's first size entry of a box (its length,
the longer side of every box shipped) or a diameter of a round object.

The catalog's moduli are calibrated so that this probe, with `GRIP_FORCES_N` and the
default `ProbeSetup`, measures Table I's softness (``bench/calibrate_softness.py``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from typing import Any

from bootstrap.sim.softbody_probe import MaterialSpec, ProbeSetup, SoftBodyProbeScene

GRIP_FORCES_N: tuple[float, float] = (3.0, 25.0)
"""Low and high grip force of each fingertip pad (N): a light hold and a firm squeeze of
a humanoid hand (the wiping force f0 is 25 N as well)."""

MAX_GRIP_FORCE_N = 50.0
"""The strongest grip the probe accepts (N)."""

TABLE_I_SOFTNESS_M: dict[str, float] = {
    "sponge_s": 0.0343,
    "sponge_m": 0.0384,
    "sponge_l": 0.0358,
    "styrofoam_cube_s": 0.00474,
    "styrofoam_cube_l": 0.00774,
    "rolled_towel": 0.0213,
    "styrofoam_ball": 0.00639,
    "cardboard_box": 0.0171,
    "plastic_bottle": 0.0263,
    "metal_can": 0.00843,
    "toilet_paper": 0.0232,
    "foam": 0.041,
}
"""Softness s (m) the paper measured (Table I), for calibration and comparison only:
the probe never reads it."""


@dataclass(frozen=True)
class ProbeResult:
    """One probe of one object.

    Attributes
    ----------
    object_id : str
        Catalog id.
    softness_m : float
        s: fingertip distance at the low grip force minus that at the high one (m).
        Each distance is read once its mean over a settle window moves less than the
        setup's tolerance (5 um by default), so s resolves about 1e-5 m: a rigid or
        thin body reads within that of 0, either sign, and is not clamped.
    height_mm : float
        h: height of the object's top above the table where the palm touched it (mm).
    grip_forces_n : (float, float)
        The low and high grip force (N).
    wall_s : float
        Wall-clock time of the probe (s), scene construction included.
    """

    object_id: str
    softness_m: float
    height_mm: float
    grip_forces_n: tuple[float, float]
    wall_s: float

    def to_dict(self) -> dict[str, Any]:
        """JSON form, the keys `bootstrap probe --json` prints: object, softness_m, height_mm, grip_forces_n, wall_s."""
        out = asdict(self)
        out["grip_forces_n"] = list(self.grip_forces_n)
        return {"object": out.pop("object_id"), **out}


def check_grip_forces(grip_forces_n: tuple[float, float]) -> tuple[float, float]:
    """Validate ``(low, high)`` grip forces; returns them as floats.

    Raises
    ------
    ValueError
        Unless ``0 < low < high <= MAX_GRIP_FORCE_N``, both finite.
    """
    try:
        low, high = (float(force) for force in grip_forces_n)
    except (TypeError, ValueError):
        raise ValueError(f"grip_forces_n = {grip_forces_n!r}: must be two numbers (low, high) in N") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high <= MAX_GRIP_FORCE_N):
        raise ValueError(
            f"grip_forces_n = ({low:g}, {high:g}): must satisfy 0 < low < high <= {MAX_GRIP_FORCE_N:g} N"
        )
    return low, high


def probe_object(
    spec: MaterialSpec,
    grip_forces_n: tuple[float, float] = GRIP_FORCES_N,
    setup: ProbeSetup = ProbeSetup(),
    gui: bool = False,
) -> ProbeResult:
    """Measure an object's softness s and height h (learn-to-wipe Sec. IV-B).

    The palm descends until it touches the object standing on the table (h); the
    fingertip pads then grasp it from the side at half that height and squeeze with
    the low, then the high grip force, each time until the pads stop (s = distance at
    low force - distance at high force).

    Parameters
    ----------
    spec : MaterialSpec
        A catalog object (`bootstrap.catalog.ObjectSpec`).
    grip_forces_n : (float, float)
        Low and high grip force per pad (N).
    setup : ProbeSetup
        Hand geometry, controller and numerics of the probe scene.
    gui : bool
        Show the probe in the PyBullet viewer.

    Returns
    -------
    ProbeResult

    Raises
    ------
    ValueError
        Invalid grip forces or material.
    ControlError
        The palm finds no top, or the pads do not come to rest.
    """
    low, high = check_grip_forces(grip_forces_n)
    started = time.perf_counter()
    with SoftBodyProbeScene(spec, setup, gui=gui) as scene:
        height_m = scene.touch_top()
        scene.grasp(height_m / 2.0)
        distance_low = scene.squeeze(low)
        distance_high = scene.squeeze(high)
    return ProbeResult(
        object_id=spec.id,
        softness_m=distance_low - distance_high,
        height_mm=height_m * 1000.0,
        grip_forces_n=(low, high),
        wall_s=time.perf_counter() - started,
    )
