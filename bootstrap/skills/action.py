"""The grounded wiping action: the periodic DMP adapted to the table with the reference object.

The record iteration 1 of the learning cycle produces and every later trial replays
(learn-to-wipe Sec. III-B); pure data, so that reading a run's log needs no simulator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from bootstrap.primitives.learned import LearnedDMP


@dataclass(frozen=True)
class GroundedAction:
    """The wiping DMP grounded on the table with the reference object (world frame, m)."""

    dmp: LearnedDMP
    reference_object: str
    reference_height_m: float
    approach_z_m: float
    reproductions: int

    @property
    def transient_s(self) -> float:
        """Duration of the transient (approach) part (s)."""
        return float(self.dmp.parameters.transient_s)

    @property
    def period_s(self) -> float:
        """Period of the wiping pattern (s)."""
        return float(self.dmp.parameters.period_s)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able form (for the run log)."""
        return {
            "dmp": self.dmp.to_dict(),
            "reference_object": self.reference_object,
            "reference_height_m": self.reference_height_m,
            "approach_z_m": self.approach_z_m,
            "reproductions": self.reproductions,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "GroundedAction":
        """Inverse of `to_dict`."""
        return cls(
            dmp=LearnedDMP.from_dict(data["dmp"]),
            reference_object=str(data["reference_object"]),
            reference_height_m=float(data["reference_height_m"]),
            approach_z_m=float(data["approach_z_m"]),
            reproductions=int(data["reproductions"]),
        )
