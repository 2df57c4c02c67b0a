"""The Python API for analysis and scripting; the CLI's `campaign` and `sweep` commands are thin layers over it.

Also reachable as ``bootstrap.load_run`` etc. (imported on first use, so that
``import bootstrap`` stays cheap)::

    import bootstrap
    frame = bootstrap.load_sweep("runs/my_sweep")          # one row per object per run
    frame.groupby(["sensor", "object"])["a"].agg(["mean", "std"])
    periods = bootstrap.load_run("runs/first", per_period=True)
    bootstrap.run_campaign("runs/glass", sensor="haptic", surface="glass", objects=["sponge_s", "foam"])

Units and columns: `bootstrap.report.frames`; sweeps: `bootstrap.sweep`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from bootstrap.errors import BadInput, shown

if TYPE_CHECKING:  # the simulator and pandas load on first use, so that a bad option fails fast
    import pandas as pd

    from bootstrap.cycle.config import ExperimentConfig
    from bootstrap.haptic.calibration import AbsorbCalibration
    from bootstrap.sweep.manifest import SweepStatus
    from bootstrap.sweep.spec import SweepSpec

__all__ = ["check_campaign_options", "check_features", "experiment", "load_run", "load_sweep", "plot_sweep", "run_campaign", "run_sweep", "sweep_status", "sweep_tables"]


def load_run(run_dir: Path | str, per_period: bool = False) -> pd.DataFrame:
    """One row per finished object of a run, its settings as columns; per period of every trial with ``per_period``."""
    from bootstrap.report.frames import run_frame
    from bootstrap.runlog import check_run_folder

    return run_frame(check_run_folder(run_dir), per_period)


def load_sweep(sweep_dir: Path | str, per_period: bool = False) -> pd.DataFrame:
    """`load_run` of every point of a sweep, concatenated, with ``point`` and the spec's settings as columns."""
    from bootstrap.sweep.aggregate import sweep_frame

    return sweep_frame(sweep_dir, per_period)


def check_features(features: str) -> str:
    """``features`` if it names a feature set (`bootstrap.models.features.FEATURES`), else `BadInput` naming ``--features``."""
    from bootstrap.models.features import FEATURES

    if features not in FEATURES:
        raise BadInput(f"--features {shown(features)}: must be one of {', '.join(FEATURES)}")
    return features


def check_campaign_options(sensor: str, surface: str, features: str) -> None:
    """`BadInput` naming ``--sensor``, ``--surface`` or ``--features`` for a value outside its choices.

    Light (no simulator): the CLI checks its options with it before the simulator loads.
    """
    from bootstrap.sensors import SENSORS
    from bootstrap.surfaces import get_surface

    if sensor not in SENSORS:
        raise BadInput(f"--sensor {shown(sensor)}: must be one of {', '.join(SENSORS)}")
    get_surface(surface)
    check_features(features)


def experiment(
    sensor: str = "camera",
    surface: str = "wood",
    grasp_pose: bool = False,
    settings: Mapping[str, Any] | None = None,
    features: str = "paper",
) -> ExperimentConfig:
    """A campaign's `ExperimentConfig` from the CLI's options and any further dotted settings (as a sweep's).

    ``features`` takes its feature set's model settings, as ``--features`` does.  Raises
    `BadInput` naming the option (``--sensor``, ``--surface``, ``--features``) or the setting.
    """
    from bootstrap.cycle.config import ExperimentConfig
    from bootstrap.sweep.settings import experiment_for

    check_campaign_options(sensor, surface, features)
    chosen = {"sensor": sensor, "surface": surface, "features": features, "grasp.enabled": grasp_pose, **(settings or {})}
    return experiment_for(chosen, "settings", ExperimentConfig())


def run_campaign(
    run: Path | str,
    objects: Sequence[str] | None = None,
    sensor: str = "camera",
    surface: str = "wood",
    seed: int = 0,
    catalog: Path | str | None = None,
    grasp_pose: bool = False,
    settings: Mapping[str, Any] | None = None,
    progress: bool = False,
    features: str = "paper",
    haptic_calibration: Path | str | AbsorbCalibration | None = None,
    catalog_option: str = "",
) -> dict[str, Any]:
    """Run (or resume) the learning cycle over ``objects`` in order, as `bootstrap campaign` does.

    ``objects`` None is the 12 of Table I; ``settings`` are further dotted config keys
    (``{"cycle.max_periods": 6}``); ``haptic_calibration`` a calibration file (as
    ``--haptic-calibration``) or calibration whose tools join the shipped ones;
    ``progress`` shows the Rich bar on stderr.  Returns the ``campaign --json`` object:
    run, rows, wall_s, sim_s, physics_steps.
    """
    from bootstrap.catalog import DEFAULT_CATALOG_DIR, check_reference, load_catalog
    from bootstrap.cycle.engine import campaign_summary, check_objects, open_cycle
    from bootstrap.cycle.results import campaign_objects
    from bootstrap.haptic.calibration import for_catalog, shipped_with_file
    from bootstrap.report.console import campaign_progress
    from bootstrap.seeding import check_seed

    check_seed(seed)
    config = experiment(sensor, surface, grasp_pose, settings, features)
    directory = DEFAULT_CATALOG_DIR if catalog is None else catalog
    specs = load_catalog(directory)
    check_reference(specs, directory)
    ids = campaign_objects(specs, objects)
    calibration = haptic_calibration
    if isinstance(calibration, (str, Path)):
        calibration = shipped_with_file(calibration, specs)
    calibration = for_catalog(calibration, specs)
    check_objects(ids, config, calibration, catalog_option)
    run = Path(run)
    _check_campaign_run(run, ids)
    started = time.perf_counter()
    with open_cycle(run, specs, seed, config, calibration) as cycle:
        with campaign_progress(len(ids), enabled=progress) as report:
            cycle.ctx.progress = report
            rows = [cycle.run_object(object_id) for object_id in ids]
    return campaign_summary(run, rows, time.perf_counter() - started)


def _check_campaign_run(run: Path, objects: Sequence[str]) -> None:
    """`BadInput` in one line when ``run`` holds a run a campaign of ``objects`` cannot resume.

    A paper-3 (mtrnn) run, an unreadable one, or one with an unfinished object that
    ``objects`` would not resume first (`bootstrap.cycle.results.check_order`).
    """
    from bootstrap.cycle.results import check_order
    from bootstrap.learned.keys import check_run_kind
    from bootstrap.runlog import RunLog

    existing = RunLog.read_existing(run)
    if existing is not None:
        with existing:
            check_run_kind(run, existing.config.sensor, paper3=False, writer=True)
            check_order(existing, objects)


def run_sweep(
    spec: Path | str | SweepSpec,
    out: Path | str,
    engine: str = "local",
    workers: int | None = None,
    address: str | None = None,
    progress: bool = False,
) -> SweepStatus:
    """Run (or resume) a sweep (a spec file or a `SweepSpec`) in ``out``; returns every point's status.

    ``engine`` "local" (a spawn process pool of ``workers``, default one per core) or
    "ray" (``address`` joins a cluster); see `bootstrap.sweep.runner.run_sweep`.
    """
    from bootstrap.report.console import sweep_progress
    from bootstrap.sweep.grid import points
    from bootstrap.sweep.runner import run_sweep as _run_sweep
    from bootstrap.sweep.spec import SweepSpec, load_spec

    checked = spec if isinstance(spec, SweepSpec) else load_spec(spec)
    with sweep_progress(len(points(checked)), enabled=progress) as report:
        return _run_sweep(checked, Path(out), engine, workers, address, report)


def sweep_status(sweep_dir: Path | str) -> SweepStatus:
    """Every point's status (done, failed with its reason, running, pending), from the run folders."""
    from bootstrap.sweep.manifest import sweep_status as status

    return status(sweep_dir)


def sweep_tables(sweep_dir: Path | str, by: Sequence[str] | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The per-object statistics and the per-condition summary of a sweep (`bootstrap.sweep.aggregate`)."""
    from bootstrap.sweep.aggregate import check_by, condition_keys, condition_summary, object_stats, sweep_frame

    frame = sweep_frame(sweep_dir)
    keys = condition_keys(sweep_dir) if by is None else check_by(by, sweep_dir)
    return object_stats(frame, keys), condition_summary(frame, keys)


def plot_sweep(sweep_dir: Path | str, out_dir: Path | str, by: Sequence[str] | None = None) -> list[Path]:
    """Write a sweep's figures (amplitude and dirt per object per condition, the learning curve); returns the files."""
    from bootstrap.files import make_output_dir
    from bootstrap.report.sweep_plots import plot_learning_curve, plot_object_stats
    from bootstrap.sweep.aggregate import check_by, condition_keys, learning_curve, object_stats, sweep_frame

    keys = condition_keys(sweep_dir) if by is None else check_by(by, sweep_dir)
    frame = sweep_frame(sweep_dir)
    if frame.empty:
        raise BadInput(f"{sweep_dir}: no finished object in any point yet; nothing to plot")
    out_dir = make_output_dir("--out", Path(out_dir))
    stats = object_stats(frame, keys)
    return [*plot_object_stats(stats, keys, out_dir), plot_learning_curve(learning_curve(frame, keys), keys, out_dir)]
