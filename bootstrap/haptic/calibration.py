"""Calibrated contact models: which (mu, sigma, f_max) a tool-medium-surface gets.

DESIGN ("Haptic particle estimator"): the contact model belongs to a tool, a medium
and a surface, as in the paper, where it was set empirically.  It is not a knob tuned
against the ground truth.  For absorbing the pink sand (every wiping trial) we
calibrate it per tool from trials the head camera can observe: wood table, arm
parked out of view after 1, 3 and 6 wiping periods, the camera's dirt level against
the estimator's (`bench/calibrate_haptic.py` writes `data/contact_models.json` and
records the seeds it used, which differ from the seeds the estimator is judged on).
The same file holds the share of its bounding box the sand heap covers, as the camera
saw it: the estimator spreads its particles uniformly over the task's dirt ellipse and
reports dirt levels on the same scale as the camera's (dirty share of the box).

On glass no camera calibration is possible (that is the point of the haptic sensor):
the wood calibration of the same tool and medium is used, which is an assumption
(the surface enters the model only through friction, which the removal does not use).

Collect and skim of glass chippings use the paper's sponge values (Fig. 7: mu = 1.0,
sigma = 0.8), as the paper did.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from typing import Any

from bootstrap.errors import BootstrapError
from bootstrap.haptic.contact_model import PAPER_SPONGE, ContactModel
from bootstrap.haptic.effects import Task

CALIBRATION_FILE = "contact_models.json"
DEFAULT_SIGMA = 0.8
"""sigma of the calibrated absorb models: the paper's sponge value; only mu is fitted per tool."""


@dataclass(frozen=True)
class AbsorbCalibration:
    """The calibration of absorbing pink sand on the wood table, per tool."""

    models: dict[str, ContactModel]
    patch_fill: float
    """Share of the dirt's bounding box the heap covers (camera, before wiping)."""
    provenance: dict[str, Any]
    sphere_indentation_share: dict[str, float] = field(default_factory=dict)
    """Per spherical tool: the share of its radius it is taken to be pressed in (its footprint)."""

    @property
    def digest(self) -> str:
        """SHA-256 of the calibration's JSON (sorted keys): a run records it and resumes only with it."""
        text = json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()

    def to_dict(self) -> dict[str, Any]:
        """JSON form (the file and the run log)."""
        return {
            "surface": "wood",
            "medium": "pink_sand",
            "task": "absorb",
            "patch_fill": self.patch_fill,
            "models": {tool: model.to_dict() for tool, model in sorted(self.models.items())},
            "sphere_indentation_share": dict(sorted(self.sphere_indentation_share.items())),
            "provenance": self.provenance,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "AbsorbCalibration":
        """Inverse of `to_dict`."""
        models = {tool: ContactModel.from_dict(values) for tool, values in data["models"].items()}
        return cls(
            models=models,
            patch_fill=float(data["patch_fill"]),
            provenance=dict(data.get("provenance", {})),
            sphere_indentation_share={k: float(v) for k, v in data.get("sphere_indentation_share", {}).items()},
        )


@lru_cache(maxsize=1)
def absorb_calibration() -> AbsorbCalibration:
    """The shipped calibration (`bootstrap/haptic/data/contact_models.json`)."""
    source = resources.files("bootstrap.haptic").joinpath("data", CALIBRATION_FILE)
    try:
        data = json.loads(source.read_text())
        return AbsorbCalibration.from_dict(data)
    except (OSError, ValueError, KeyError) as exc:
        raise BootstrapError(
            f"{source}: unreadable haptic calibration ({exc}); regenerate it with python bench/calibrate_haptic.py"
        ) from None


def contact_model_for(tool_id: str, task: Task | str, surface: str = "wood") -> ContactModel:
    """The contact model of ``tool_id`` doing ``task`` on ``surface`` (see the module docstring)."""
    task = Task(task)
    if task is not Task.ABSORB:
        return PAPER_SPONGE
    models = absorb_calibration().models
    if tool_id not in models:
        raise BootstrapError(
            f"no haptic calibration for tool {tool_id!r} (calibrated: {', '.join(sorted(models))}); "
            "run python bench/calibrate_haptic.py"
        )
    return models[tool_id]
