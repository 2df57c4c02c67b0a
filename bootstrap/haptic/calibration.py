"""Calibrated contact models: which (mu, sigma, f_max) a tool-medium-surface gets.

DESIGN ("Haptic particle estimator"): the contact model belongs to a tool, a medium
and a surface, as in the paper, where it was set empirically.  It is not a knob tuned
against the ground truth.  For absorbing the pink sand (every wiping trial) we
calibrate it per tool from trials the head camera can observe: wood table, arm
parked out of view after 1, 3 and 6 wiping periods, the camera's dirt level against
the estimator's.  This module is the pure part: `fit_absorb_model` (the grid search of
mu, f_max and a sphere's indentation against the camera's d / d_start) and the
calibration as data (`AbsorbCalibration`: JSON, digest, merging, the user's file).  The
camera-observed trials that feed it are an application
(`bootstrap.experiments.haptic_calibration`), run by `bootstrap calibrate-haptic`, by the
learning cycle's own calibration stage for a tool without a model, and by
`bench/calibrate_haptic.py`, which writes the shipped `data/contact_models.json` with
the seeds it used (they differ from the seeds the estimator is judged on).  A
calibration holds the share of its bounding box the sand heap covers, as the camera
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
import math
import statistics
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from bootstrap.catalog import DEFAULT_CATALOG_DIR, ObjectSpec, catalog_option, from_shipped_catalog, is_entry_id, load_catalog
from bootstrap.errors import BadInput, BootstrapError
from bootstrap.geometry import Footprint
from bootstrap.haptic.contact_model import PAPER_SPONGE, ContactModel
from bootstrap.haptic.effects import Task
from bootstrap.haptic.estimator import absorb_survivors, label_record
from bootstrap.haptic.particles import ParticleSet
from bootstrap.haptic.record import HapticRecord
from bootstrap.haptic.surface import SampleLabel

CALIBRATION_FILE = "contact_models.json"
DEFAULT_SIGMA = 0.8
"""sigma of the calibrated absorb models: the paper's sponge value; only mu is fitted per tool."""

SPHERE_INDENTATION_SHARE = 0.1
"""Default share of its radius a sphere is taken to be pressed in, for its footprint (geometry
only: the robot does not know the material); the calibration may set it per tool."""

MU_GRID: tuple[float, ...] = tuple(float(mu) for mu in np.round(np.arange(-3.5, 1.5001, 0.1), 3))
"""mu of eq. (6) searched by `fit_absorb_model`."""

F_MAX_FACTORS: tuple[float, ...] = (1.0, 1.5, 2.0, 3.0)
"""Saturation f_max of eq. (3) searched, as multiples of the desired force: above 1, the estimator
sees that pressing harder than f0 (a trial starting from a0 = 1 with a stiff tool) cleans faster."""

INDENTATION_GRID: tuple[float, ...] = (SPHERE_INDENTATION_SHARE, 0.15, 0.2, 0.3)
"""A sphere's footprint searched: the share of its radius pressed in (flat tools touch with their face)."""


class MissingCalibration(BootstrapError):
    """A tool has no absorb contact model in the calibration at hand; ``tool`` names it."""

    def __init__(self, tool: str, calibrated: Sequence[str]) -> None:
        super().__init__(f"no haptic calibration for tool {tool!r} (calibrated: {', '.join(sorted(calibrated))})")
        self.tool = tool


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
        """Inverse of `to_dict`; ValueError naming the key (``models.<tool>``, ``patch_fill``, ...) of a bad or missing value."""
        models = {
            tool: _contact_model(f"models.{tool}", values) for tool, values in _table(data, "models").items()
        }
        if "patch_fill" not in data:
            raise ValueError("missing key patch_fill")
        return cls(
            models=models,
            patch_fill=_number("patch_fill", data["patch_fill"]),
            provenance=dict(_table(data, "provenance")),
            sphere_indentation_share={
                tool: _number(f"sphere_indentation_share.{tool}", share)
                for tool, share in _table(data, "sphere_indentation_share").items()
            },
        )

    def covers(self, tool_id: str) -> bool:
        """Whether the calibration has an absorb model for ``tool_id``."""
        return tool_id in self.models

    def model_for(self, tool_id: str) -> ContactModel:
        """The absorb contact model of ``tool_id``; `MissingCalibration` if it has none."""
        if tool_id not in self.models:
            raise MissingCalibration(tool_id, list(self.models))
        return self.models[tool_id]

    def merged(self, other: "AbsorbCalibration") -> "AbsorbCalibration":
        """This calibration with ``other``'s tools added (or replaced).

        The heap's share of its box (``patch_fill``) stays this one's: it belongs to the
        dirt and the camera, not to a tool, and this one's is the median of more trials.
        ``other``'s provenance is kept per tool under ``provenance["tools_from"]``.
        """
        shares = {tool: share for tool, share in self.sphere_indentation_share.items() if tool not in other.models}
        shares.update(other.sphere_indentation_share)
        tools_from = dict(self.provenance.get("tools_from", {}))
        tools_from.update({tool: other.provenance for tool in sorted(other.models)})
        return AbsorbCalibration(
            models={**self.models, **other.models},
            patch_fill=self.patch_fill,
            provenance={**self.provenance, "tools_from": tools_from},
            sphere_indentation_share=shares,
        )


def _table(data: dict[str, Any], key: str) -> dict[str, Any]:
    """``data[key]`` (an empty table when absent) if it is a JSON object; else ValueError naming the key."""
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{key} = {value!r}: must be an object")
    return value


def _number(key: str, value: Any) -> float:
    """A JSON number as float; else ValueError naming the key (a bool or a string is not a number)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key} = {value!r}: must be a number")
    return float(value)


def _contact_model(key: str, values: Any) -> ContactModel:
    """A tool's `ContactModel` from its JSON object; ValueError naming the key."""
    if not isinstance(values, dict):
        raise ValueError(f"{key} = {values!r}: must be an object of contact model parameters")
    try:
        return ContactModel.from_dict(values)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{key}: {error}") from None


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


def calibration_or_shipped(calibration: AbsorbCalibration | None) -> AbsorbCalibration:
    """``calibration``, or the shipped one for None."""
    return absorb_calibration() if calibration is None else calibration


def shipped_with_file(path: str | Path, catalog: Mapping[str, ObjectSpec] | None = None) -> AbsorbCalibration:
    """The shipped calibration with the tools of a user's ``--haptic-calibration`` file (`load_calibration_file`) added.

    With ``catalog``, a tool the file was calibrated on as another object than the
    catalog's of that id (the file records each tool's `material_record`; a file without
    the record, from before it, is taken as it is) is `BadInput`: its model would be used
    on an object it was not fitted to.  So is a record that is not JSON objects (edited by hand).
    """
    calibration = load_calibration_file(path)
    where = f"--haptic-calibration {path}"
    recorded = calibration.provenance.get("materials", {})
    if not isinstance(recorded, dict):
        raise BadInput(f"{where}: provenance.materials = {recorded!r}: must be an object of each tool's record, as calibrate-haptic writes it")
    for tool in sorted(calibration.models):
        if catalog is None or tool not in catalog or tool not in recorded:
            continue
        if not isinstance(recorded[tool], dict):
            raise BadInput(f"{where}: provenance.materials.{tool} = {recorded[tool]!r}: must be an object, as calibrate-haptic writes it")
        now = material_record(catalog[tool])
        changed = [key for key in now if key not in recorded[tool] or recorded[tool][key] != now[key]]
        if changed:
            key, spec = changed[0], catalog[tool]
            there = f"{key} {recorded[tool][key]!r} there" if key in recorded[tool] else f"no {key} there"
            option = catalog_option(None if from_shipped_catalog(spec) else Path(spec.source).parent)
            raise BadInput(
                f"{where}: {tool} was calibrated as another object ({there}, {now[key]!r} in {catalog[tool].source}): "
                f"calibrate it again with bootstrap calibrate-haptic {tool}{option} --out FILE"
            )
    return absorb_calibration().merged(calibration)


def material_record(spec: ObjectSpec) -> dict[str, Any]:
    """What a contact model depends on, as JSON: the object's shape, size (mm), mass, material and hidden efficacy (not its name)."""
    return {
        "shape": str(spec.shape), "size_mm": [float(v) for v in spec.size_mm], "mass_kg": spec.mass_kg,
        "youngs_modulus_pa": spec.youngs_modulus_pa, "poisson_ratio": spec.poisson_ratio, "friction": spec.friction,
        "cleaning_efficacy": spec.cleaning_efficacy,
    }


@lru_cache(maxsize=1)
def _shipped_materials() -> dict[str, dict[str, Any]]:
    """`material_record` of every object of the shipped catalog, on which the shipped models were calibrated."""
    return {object_id: material_record(spec) for object_id, spec in load_catalog(DEFAULT_CATALOG_DIR).items()}


def for_catalog(calibration: AbsorbCalibration | None, catalog: Mapping[str, ObjectSpec]) -> AbsorbCalibration | None:
    """``calibration`` (None: the shipped one) without the shipped models of tools ``catalog`` redefines.

    The shipped models were calibrated on the shipped catalog's objects.  A catalog object
    that keeps a shipped id but has another geometry, material or efficacy (a copied and
    edited ``foam.toml``) is another tool: it gets no shipped model and is calibrated
    like any new one.  Models from the user's ``--haptic-calibration`` file are kept.
    Returns ``calibration`` itself (None stays None) when the catalog redefines nothing.
    """
    base = calibration_or_shipped(calibration)
    from_file = set(base.provenance.get("tools_from", {}))
    shipped = _shipped_materials()
    redefined = sorted(
        tool for tool in base.models
        if tool not in from_file and tool in catalog and tool in shipped and material_record(catalog[tool]) != shipped[tool]
    )
    if not redefined:
        return calibration
    return AbsorbCalibration(
        models={tool: model for tool, model in base.models.items() if tool not in redefined},
        patch_fill=base.patch_fill,
        provenance={**base.provenance, "redefined_by_catalog": redefined},
        sphere_indentation_share={
            tool: share for tool, share in base.sphere_indentation_share.items() if tool not in redefined
        },
    )


def contact_model_for(tool_id: str, task: Task | str, calibration: AbsorbCalibration | None = None) -> ContactModel:
    """The contact model of ``tool_id`` doing ``task`` (see the module docstring).

    Absorb takes the tool's model from ``calibration`` (default: the shipped one; on any
    surface, see the module docstring), collect and skim the paper's sponge.
    `MissingCalibration` for an absorb tool the calibration lacks.
    """
    if Task(task) is not Task.ABSORB:
        return PAPER_SPONGE
    return calibration_or_shipped(calibration).model_for(tool_id)


def load_calibration_file(path: str | Path) -> AbsorbCalibration:
    """Read a calibration file a user gives (as `bootstrap calibrate-haptic --out` writes it).

    UTF-8 JSON; a byte order mark at its start (as some Windows editors write) is
    accepted and skipped, as in the TOML files.

    Raises
    ------
    BadInput
        One line naming ``--haptic-calibration``, the file and what is wrong.
    """
    where = f"--haptic-calibration {path}"
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8-sig"))
    except OSError as error:
        raise BadInput(f"{where}: cannot read the file: {error.strerror or error}") from None
    except RecursionError:
        raise BadInput(f"{where}: not a JSON calibration file (nested too deeply)") from None
    except ValueError as error:  # not UTF-8, not JSON, or an integer of thousands of digits
        detail = str(error).splitlines()[0]
        if "integer string conversion" in detail:
            detail = "a number of thousands of digits"
        raise BadInput(f"{where}: not a JSON calibration file ({detail})") from None
    if not isinstance(data, dict):
        raise BadInput(f"{where}: expected a JSON object as bootstrap calibrate-haptic --out writes it")
    for key, value in (("surface", "wood"), ("medium", "pink_sand"), ("task", "absorb")):
        given = f"{key} = {data[key]!r}" if key in data else f"no {key}"
        if data.get(key) != value:
            raise BadInput(f"{where}: {given}: must be {value!r} (a camera calibration of absorbing sand)")
    models = data.get("models")
    if not isinstance(models, dict) or not models:
        raise BadInput(f"{where}: models must be an object with at least one tool")
    for key in ("models", "sphere_indentation_share"):
        tools = data.get(key)
        for tool in tools if isinstance(tools, dict) else ():
            if not is_entry_id(tool):
                raise BadInput(
                    f"{where}: {key} names tool {tool!r}: must be a catalog id (1-100 lowercase letters, "
                    "digits and underscores)"
                )
    try:
        calibration = AbsorbCalibration.from_dict(data)
    except (KeyError, TypeError, ValueError) as error:
        raise BadInput(f"{where}: {str(error).splitlines()[0] if str(error) else type(error).__name__}") from None
    if not (math.isfinite(calibration.patch_fill) and 0.0 < calibration.patch_fill <= 1.0):
        raise BadInput(f"{where}: patch_fill = {calibration.patch_fill}: must be in (0, 1]")
    for tool, share in calibration.sphere_indentation_share.items():
        if not (math.isfinite(share) and 0.0 < share < 1.0):
            raise BadInput(f"{where}: sphere_indentation_share.{tool} = {share}: must be in (0, 1)")
    return calibration


@dataclass(frozen=True)
class CalibrationTrial:
    """One camera-observed calibration trial of a tool (what `fit_absorb_model` needs).

    Attributes
    ----------
    periods : wiping periods of the trial.
    record : its telemetry (TCP positions and wrist forces), as the haptic sensor reads it.
    camera_start, camera_end : the head camera's dirt level before the trial and after
        it with the arm parked out of view.
    centre_xy_m, radii_m : the task's dirt ellipse, where the particles start (m).
    physics_steps : physics steps the trial took (for a run's totals).
    """

    periods: int
    record: HapticRecord
    camera_start: float
    camera_end: float
    centre_xy_m: tuple[float, float]
    radii_m: tuple[float, float]
    physics_steps: int = 0

    @property
    def observed_remaining(self) -> float:
        """The camera's remaining share, d / d_start."""
        return self.camera_end / self.camera_start


@dataclass(frozen=True)
class AbsorbFit:
    """The result of `fit_absorb_model` for one tool."""

    model: ContactModel
    indentation_share: float | None
    """The sphere's indentation share chosen (None for a flat tool)."""
    rms_remaining: float
    """RMS of the estimator's remaining share minus the camera's d / d_start over the trials."""


def fit_absorb_model(
    trials: Sequence[CalibrationTrial],
    footprints: Mapping[float | None, Footprint],
    seed: int,
    particles: int,
    force_target_n: float,
    sigma: float = DEFAULT_SIGMA,
    mu_grid: Sequence[float] = MU_GRID,
    f_max_factors: Sequence[float] = F_MAX_FACTORS,
) -> AbsorbFit:
    """Grid search of (footprint, f_max, mu) for the absorb model closest to the camera.

    For every candidate the per-grain absorb estimate (`bootstrap.haptic.estimate_effect`
    with ``per_grain=True``) of each trial is compared with the camera's d / d_start; the
    candidate with the smallest RMS over the trials wins (the first one on ties, in the
    order footprints, then f_max, then mu).  Each trial's particles (``particles`` of
    them, uniform over its dirt ellipse), RANSAC seed and grain draws come from
    ``numpy.random.default_rng(seed)`` exactly as `estimate_effect` draws them, so a
    candidate's estimate equals the sensor's; the records are labelled once per f_max
    (mu does not change the labels).

    Parameters
    ----------
    trials : the tool's calibration trials.
    footprints : the candidate footprints by indentation share, in search order
        (``{None: face}`` for a flat tool).
    seed : the seed of the particles and draws.
    particles : particles per estimate (the haptic sensor's count).
    force_target_n : f_norm of eq. (3), the wiping force (N).
    sigma, mu_grid, f_max_factors : the model's sigma and the grids searched.
    """
    if not trials:
        raise ValueError("fit_absorb_model needs at least one trial")
    observed = np.array([trial.observed_remaining for trial in trials])
    prepared = []
    for trial in trials:
        rng = np.random.default_rng(seed)
        start = ParticleSet.uniform_ellipse(rng, particles, trial.centre_xy_m, trial.radii_m)
        ransac_seed = int(rng.integers(2**31 - 1))
        prepared.append((trial.record, start, ransac_seed, rng.random(particles)))
    best = (math.inf, 0.0, 0.0, None)
    for share, footprint in footprints.items():
        for factor in f_max_factors:
            f_max = factor * force_target_n
            labelling = ContactModel(mu=0.0, sigma=sigma, f_max_n=f_max, f_norm_n=force_target_n)
            labelled = [label_record(record, labelling, ransac_seed) for record, _, ransac_seed, _ in prepared]
            for mu in mu_grid:
                model = ContactModel(mu=float(mu), sigma=sigma, f_max_n=f_max, f_norm_n=force_target_n)
                predicted = np.empty(len(prepared))
                for k, ((_, start, _, draws), labels) in enumerate(zip(prepared, labelled)):
                    contact = labels.labels == SampleLabel.CONTACT
                    probability = model.effect_probability(model.normalized_force(labels.normal_n))[contact]
                    survivors = absorb_survivors(start.positions, labels.tcp_m[contact, :2], probability, footprint, draws)
                    predicted[k] = np.count_nonzero(start.active & survivors) / len(start)
                rms = float(np.sqrt(np.mean((predicted - observed) ** 2)))
                if rms < best[0]:
                    best = (rms, float(mu), f_max, share)
    rms, mu, f_max, share = best
    return AbsorbFit(ContactModel(mu=mu, sigma=sigma, f_max_n=f_max, f_norm_n=force_target_n), share, rms)


def combine_calibrations(
    tools: Sequence[tuple[str, AbsorbFit, Sequence[CalibrationTrial]]], provenance: Mapping[str, Any]
) -> AbsorbCalibration:
    """One calibration of several tools' fits; ``patch_fill`` is the median camera start of all their trials."""
    starts = [trial.camera_start for _, _, trials in tools for trial in trials]
    fits = {
        tool: {
            "rms_remaining": fit.rms_remaining,
            "camera": [[trial.periods, trial.camera_start, trial.camera_end] for trial in trials],
        }
        for tool, fit, trials in tools
    }
    return AbsorbCalibration(
        models={tool: fit.model for tool, fit, _ in tools},
        patch_fill=float(statistics.median(starts)),
        provenance={**provenance, "fits": fits},
        sphere_indentation_share={tool: fit.indentation_share for tool, fit, _ in tools if fit.indentation_share is not None},
    )
