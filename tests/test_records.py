"""Typed records: round trips, checked decoding that names the bad field, and the whole config in the run."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from bootstrap.catalog import load_catalog
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.cycle.engine import run_config
from bootstrap.cycle.records import (
    ExecutionRecord,
    ExperimentRecord,
    GroundRecord,
    GroundSample,
    ModelRecord,
    PeriodSummary,
    TrialSummary,
)
from bootstrap.records import RecordError
from bootstrap.runlog import compare

CATALOG = load_catalog()


def _trial(**changes) -> TrialSummary:
    base = TrialSummary(
        steps_to_band=42, amplitude_start=1.0, amplitude=0.9, adapt=True, periods=2, dirt_level=0.2,
        dirt_truth=0.21, dirt_truth_start=0.75, force_in_band=0.9,
        per_period=(PeriodSummary(0.95, 24.0, 0.8, 0.4, dirt_camera=0.38, dirt_haptic=0.41),
                    PeriodSummary(0.9, 25.1, 0.9, 0.21, dirt_haptic=0.2)),
        sim_s=5.0, physics_steps=1200,
    )
    return replace(base, **changes)


def test_stage_records_survive_json() -> None:
    """Each stage record read back from its JSON text equals itself (tuples, None, nested records)."""
    records = [
        ExperimentRecord(0.03, 79.0, None, None, _trial(), (_trial(adapt=False, steps_to_band=None),)),
        GroundRecord((GroundSample("experiment", 0.03, 79.0, 0.9, 0.2),)),
        ModelRecord(3, 5, 0.91, None),
        ExecutionRecord(0.91, "f_A", _trial(adapt=False), _trial()),
    ]
    for record in records:
        text = json.dumps(record.to_dict(), allow_nan=False)
        assert type(record).from_dict(json.loads(text)) == record


@pytest.mark.parametrize(
    "mutate, named",
    [
        (lambda d: d["main"].update(amplitude="x"), "experiment.main.amplitude: expected a number"),
        (lambda d: d["main"]["per_period"][1].update(dirt_truth=None), "main.per_period[1].dirt_truth"),
        (lambda d: d.pop("main"), "missing key 'main'"),
        (lambda d: d.update(surprise=1), "unknown key 'surprise'"),
        (lambda d: d["main"].update(adapt=1), "main.adapt: expected true or false"),
        (lambda d: d.update(exploration={}), "exploration: expected an array"),
    ],
)
def test_a_payload_of_the_wrong_shape_is_named(mutate, named: str) -> None:
    """Valid JSON of the wrong structure raises RecordError naming the field, not AttributeError later."""
    data = ExperimentRecord(0.03, 79.0, 0.9, 0.1, _trial(), ()).to_dict()
    mutate(data)
    with pytest.raises(RecordError, match=named.replace("[", r"\[").replace("]", r"\]")):
        ExperimentRecord.from_dict(data, "experiment")


def test_older_payloads_without_optional_readings_still_read() -> None:
    """A period logged before a sensor field existed (no dirt_camera key) reads with None there."""
    data = _trial().to_dict()
    del data["per_period"][0]["dirt_camera"]
    assert TrialSummary.from_dict(data).per_period[0].dirt_camera is None


def test_the_whole_experiment_config_goes_into_the_run() -> None:
    """ExperimentConfig round-trips through the run's parameters; a changed default is named on compare."""
    config = ExperimentConfig()
    stored = run_config(CATALOG, 0, config)
    assert ExperimentConfig.from_parameters(stored.sensor, stored.parameters["experiment"]) == config
    changed = replace(config, wipe=replace(config.wipe, force_target_n=20.0))
    other = replace(config.world, grip_stiffness_n_m=5.0e3)
    assert compare(stored, run_config(CATALOG, 0, changed)) == ["parameters.experiment.wipe.force_target_n"]
    assert compare(stored, run_config(CATALOG, 0, replace(config, world=other))) == [
        "parameters.experiment.world.grip_stiffness_n_m"
    ]
    assert compare(stored, run_config(CATALOG, 0, replace(config, world=replace(config.world, surface="glass")))) == ["parameters.experiment.world.surface"]
    assert compare(stored, run_config(CATALOG, 0, replace(config, sensor="haptic"))) == ["sensor"]


def test_an_unknown_sensor_is_refused() -> None:
    """The config refuses a sensor it does not know (the CLI turns this into exit 2 before)."""
    with pytest.raises(ValueError, match="sensor"):
        ExperimentConfig(sensor="sonar")
