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
