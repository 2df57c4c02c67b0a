"""How the held object sits in the hand: the grasp-pose model and one drawn grasp.

On the real robot an operator re-orients each object in ARMAR's pneumatic hand before
it wipes (learn-to-wipe Sec. V), so no two trials hold it alike; the paper explains the
spread of the hard objects' amplitudes by it ("a slight difference of the object pose
in hand can produce very different results").  `GraspPoseModel` is that variation:
each world that holds an object draws a `GraspOffset` from it, which moves the object
in the hand and which the robot never learns (its controller, its TCP and its sensors'
tool models keep the nominal grasp).  The magnitudes and their reasons are in
docs/decisions.md ("Simulation").

Frame: the object's own (z up along its height, origin at the bottom face's centre, as
in `bootstrap.sim.arm_model.tool_in_flange`).  The offset is a translation of the
object (lateral x, y; vertical z, positive = the object sits higher in the hand) and a
tilt about its x and y axes through the top face's centre, where the fingers hold it.
Pure numpy and scipy; `bootstrap.sim.world` applies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from bootstrap.records import Record

TRUNCATION_SD = 2.0
"""Each component is a normal draw truncated at this many standard deviations."""

MAX_OFFSET_SD_MM = 20.0
"""The largest lateral and vertical spread a grasp may be given (mm): a sanity bound, as the
other settings have; truncated at `TRUNCATION_SD`, 40 mm is about half a held object's width."""

MAX_TILT_SD_DEG = 10.0
"""The largest tilt spread a grasp may be given (degrees): a sanity bound, 20 degrees truncated."""


@dataclass(frozen=True)
class GraspOffset(Record):
    """One grasp of one object: where it sits in the hand against the nominal grasp (mm, degrees)."""

    x_mm: float
    y_mm: float
    z_mm: float
    tilt_x_deg: float
    tilt_y_deg: float

    def matrix(self, height_m: float) -> np.ndarray:
        """Transform (4, 4) from the nominal object frame to the displaced one (m).

        The tilt turns the object about its top face's centre (``height_m`` above its
        bottom), then the translation moves it.
        """
        pivot = np.array([0.0, 0.0, height_m])
        from scipy.spatial.transform import Rotation  # lazy: reading a run log imports GraspOffset

        rotation = Rotation.from_euler("xy", [self.tilt_x_deg, self.tilt_y_deg], degrees=True).as_matrix()
        transform = np.eye(4)
        transform[:3, :3] = rotation
        transform[:3, 3] = pivot - rotation @ pivot + np.array([self.x_mm, self.y_mm, self.z_mm]) / 1000.0
        return transform


@dataclass(frozen=True)
class GraspPoseModel(Record):
    """The spread of grasps after an operator re-oriented the object in the hand.

    Attributes
    ----------
    enabled : draw a grasp for every world that holds an object (False: the nominal grasp).
    lateral_sd_mm : standard deviation of the object's x and y offset in the hand (mm).
    slip_sd_mm : standard deviation of its vertical offset (mm).
    tilt_sd_deg : standard deviation of its tilt about x and about y (degrees).

    Every component is normal, truncated at `TRUNCATION_SD` standard deviations.
    """

    enabled: bool = False
    lateral_sd_mm: float = 2.0
    slip_sd_mm: float = 1.5
    tilt_sd_deg: float = 0.75

    def __post_init__(self) -> None:
        for name, most in (("lateral_sd_mm", MAX_OFFSET_SD_MM), ("slip_sd_mm", MAX_OFFSET_SD_MM),
                           ("tilt_sd_deg", MAX_TILT_SD_DEG)):
            value = getattr(self, name)
            if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                    or not 0 <= value <= most):
                raise ValueError(f"{name} = {value!r}: must be a finite number >= 0 and <= {most:g}")

    def draw(self, rng: np.random.Generator) -> GraspOffset:
        """One grasp: five truncated-normal components, in the order x, y, z, tilt x, tilt y."""
        from scipy.stats import truncnorm  # lazy, as above

        unit = truncnorm.rvs(-TRUNCATION_SD, TRUNCATION_SD, size=5, random_state=rng)
        scale = np.array([self.lateral_sd_mm, self.lateral_sd_mm, self.slip_sd_mm, self.tilt_sd_deg, self.tilt_sd_deg])
        return GraspOffset(*(float(v) for v in unit * scale))
