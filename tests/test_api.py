"""The Python API: the package's lazy face, and bad input refused before any work (no simulation)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import bootstrap
from bootstrap import api
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.errors import BadInput

ROOT = Path(__file__).resolve().parent.parent


def test_import_bootstrap_stays_cheap_and_the_api_comes_on_first_use():
    """`import bootstrap` loads neither pandas nor the API; `bootstrap.load_run` is api.load_run."""
    code = (
        "import sys, bootstrap; print('pandas' in sys.modules, 'bootstrap.api' in sys.modules); "
        "f = bootstrap.load_sweep; print('bootstrap.api' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True).stdout.split()
    assert out == ["False", "False", "True"]
    assert bootstrap.load_run is api.load_run and bootstrap.run_sweep is api.run_sweep
    assert {"load_run", "load_sweep", "run_campaign", "run_sweep"} <= set(dir(bootstrap))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        bootstrap.nothing  # noqa: B018


def test_the_campaign_config_follows_the_cli_and_takes_dotted_settings():
    """experiment() is the CLI's defaults (grasp off), with further dotted settings as in a sweep spec."""
    assert api.experiment() == ExperimentConfig()
    config = api.experiment("haptic", "glass", True, {"cycle.max_periods": 5})
    assert (config.sensor, config.surface, config.grasp.enabled, config.cycle.max_periods) == ("haptic", "glass", True, 5)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"sensor": "sonar"}, "--sensor sonar: must be one of camera, haptic"),
        ({"surface": "sand"}, "--surface sand: must be one of wood, glass"),
        ({"seed": -1}, "--seed = -1"),
        ({"objects": ["sponge_s", "sponge_s"]}, "names an object twice"),
        ({"objects": ["spnge_s"]}, "did you mean sponge_s"),
        ({"settings": {"cycle.max_periods": 0}}, "cycle.max_periods = 0: must be an integer >= 1"),
    ],
)
def test_run_campaign_refuses_bad_settings_before_any_work(tmp_path, kwargs, fragment):
    """Bad settings raise BadInput naming the option or setting, and no run folder is made."""
    with pytest.raises(BadInput, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        api.run_campaign(tmp_path / "run", **kwargs)
    assert not (tmp_path / "run").exists()


def test_loading_a_folder_without_a_run_or_sweep_names_it(tmp_path):
    """load_run and load_sweep on an empty folder raise BadInput naming it."""
    with pytest.raises(BadInput, match="no run log there"):
        api.load_run(tmp_path)
    with pytest.raises(BadInput, match="not a sweep folder"):
        api.load_sweep(tmp_path)


def test_reading_a_run_loads_no_simulator_and_no_scientific_stack():
    """The table's reader (cycle.results, report.table) imports neither pybullet nor scipy, scikit-learn or pandas."""
    code = (
        "import sys, bootstrap.cycle.results, bootstrap.report.table; "
        "print(sorted(m for m in ('pybullet', 'scipy', 'sklearn', 'pandas', 'torch', 'cv2') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True).stdout
    assert out.strip() == "[]"


def _run_with_an_unfinished_object(run: Path) -> None:
    """A default-settings run (seed 0) where sponge_s is done and foam (iteration 2) was killed after its explore stage."""
    from bootstrap.catalog import load_catalog
    from bootstrap.cycle.engine import run_config
    from bootstrap.runlog import RunLog

    with RunLog.open(run, run_config(load_catalog(), 0, ExperimentConfig())) as log:
        for stage in ("ground_action", "explore", "experiment", "ground", "model", "execution"):
            log.record_stage("sponge_s", 1, stage, {})
        log.record_stage("foam", 2, "explore", {})


@pytest.mark.parametrize("objects", [["metal_can"], ["sponge_s", "metal_can", "foam"]], ids=["cycle", "campaign"])
def test_a_resume_that_would_start_an_object_before_the_unfinished_one_is_refused_and_writes_nothing(tmp_path, objects):
    """Resuming in another order (a new object before the one killed mid-way) is one line naming both and the way out; the run is left byte for byte."""
    run = tmp_path / "run"
    _run_with_an_unfinished_object(run)
    before = {path.name: path.read_bytes() for path in run.rglob("*") if path.is_file()}
    expected = (
        f"run {run}: foam (iteration 2) is unfinished; finish it before starting metal_can "
        f"(bootstrap cycle foam --run {run} with the run's own --catalog and --haptic-calibration if it was "
        f"given them, or foam first in --objects)"
    )
    with pytest.raises(BadInput, match=expected.replace("(", r"\(").replace(")", r"\)")):
        api.run_campaign(run, objects=objects)
    assert {path.name: path.read_bytes() for path in run.rglob("*") if path.is_file()} == before


def test_the_learning_cycle_itself_never_starts_an_object_before_the_unfinished_one(tmp_path):
    """Under the lease too (the API's engine, not only the CLI's check): the unfinished object or a done one may go, a new one may not."""
    from bootstrap.catalog import load_catalog
    from bootstrap.cycle.engine import open_cycle
    from bootstrap.cycle.results import check_order

    run = tmp_path / "run"
    _run_with_an_unfinished_object(run)
    with open_cycle(run, load_catalog(), 0) as cycle:
        for allowed in (["sponge_s"], ["foam"], ["sponge_s", "foam", "metal_can"], ["foam", "metal_can"]):
            check_order(cycle.ctx.log, allowed)
        with pytest.raises(BadInput, match="foam \\(iteration 2\\) is unfinished; finish it before starting metal_can"):
            cycle.run_object("metal_can")
        assert not cycle.ctx.log.stages(object="metal_can")
