"""Command line of wipe-bootstrap (console script ``bootstrap``; also ``python cli.py``).

Thin by design: parse, call one library function, print.  Exit codes: 0 success,
2 bad input (one line on stderr naming the file or option, the value and what is
allowed; nothing written), 130 interrupted (SIGINT or SIGTERM: the run's lease is
released on the way out), 141 the reader of stdout closed it early (no message),
1 anything else.  Every failure is one line on stderr with
control characters escaped; ``bootstrap --debug ...`` prints the traceback before it.
"""

from __future__ import annotations

import os

# One BLAS thread: the arrays are small, and a second thread only fights the render server
# (or another job) for the other core; results are the same bit for bit.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import json  # noqa: E402
import math
import signal
import sqlite3
import sys
import threading
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Optional

try:  # the imports take about 0.2 s; a Ctrl-C in them has nothing to release and nothing written
    import typer

    from typer import Abort

    try:  # Typer >= 0.25 vendors Click; its exceptions are not the installed click's
        from typer._click.exceptions import NoArgsIsHelpError, UsageError
    except ImportError:  # pragma: no cover - older Typer on plain Click
        from click.exceptions import NoArgsIsHelpError, UsageError

    from bootstrap.catalog import REFERENCE_OBJECT, catalog_option
    from bootstrap.errors import BadInput, BootstrapError
    from bootstrap.learned.keys import JITTER_ALLOWED, MAX_EVALUATION_JITTER_M, MAX_EVALUATION_TRIALS, TRIALS_ALLOWED
    from bootstrap.seeding import SEED_ALLOWED
    from bootstrap.skills.limits import AMPLITUDE_ALLOWED, MAX_AMPLITUDE, MAX_PERIODS, MAX_PUSHES, PERIODS_ALLOWED, PUSHES_ALLOWED
    from bootstrap.sweep import WORKERS_ALLOWED
except KeyboardInterrupt:
    print("bootstrap: interrupted", file=sys.stderr)
    raise SystemExit(130) from None


class _OnceCommand(typer.core.TyperCommand):
    """A command that refuses an option of one value given more than once, where the last would silently win.

    ``--help`` still wins (as over any bad value), and completion's resilient parse is left alone.
    """

    def parse_args(self, ctx, args: list[str]) -> list[str]:
        if not ctx.resilient_parsing:
            _, _, order = self.make_parser(ctx).parse_args(args=list(args))  # each occurrence, in order
            if self.get_help_option(ctx) in order:
                return super().parse_args(ctx, args)
            seen: set[str] = set()
            for param in order:
                if param.param_type_name != "option" or param.multiple or param.count or param.is_flag:
                    continue
                if param.name in seen:
                    values = _values_given(param, self.get_params(ctx), args)
                    raise BadInput(f"{param.opts[0]} given {len(values)} times ({', '.join(values)}): give it once")
                seen.add(param.name)
        return super().parse_args(ctx, args)


def _values_given(option, params: list, args: list[str]) -> list[str]:
    """The values ``option`` was given in ``args`` (``--name VALUE`` or ``--name=VALUE``), read as the parser reads them.

    ``params`` are the command's; a token another option takes as its value (``--address --out``)
    is that option's, not an occurrence of ``option``.
    """
    takes = {}  # each option name: how many tokens after it are its value
    for param in params:
        if param.param_type_name == "option":
            for name in (*param.opts, *param.secondary_opts):
                takes[name] = 0 if param.is_flag or param.count else param.nargs
    values, index = [], 0
    while index < len(args):
        token = args[index]
        index += 1
        if token == "--":
            break
        name, equals, value = token.partition("=")
        if equals and name in takes:
            if name in option.opts:
                values.append(value)
            continue
        count = takes.get(token, 0)
        if token in option.opts:
            values.extend(args[index:index + count])
        index += count
    return values


class _Typer(typer.Typer):
    """Typer whose commands are `_OnceCommand`s."""

    def command(self, *args, **kwargs):
        kwargs.setdefault("cls", _OnceCommand)
        return super().command(*args, **kwargs)


app = _Typer(
    name="bootstrap",
    help=(
        "Structural bootstrapping of robotic wiping in PyBullet: an ARMAR-like arm learns, "
        "object after object, which DMP amplitude to wipe with and what dirt level to expect."
    ),
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


@dataclass
class _Session:
    """What `main` needs to know about the invocation once a command has failed or been interrupted."""

    debug: bool = False
    resumable: bool = False
    """A run is being written: an interrupt says it can be resumed."""


_session = _Session()


# The value column of --help: nothing for a flag, DIR or FILE for a path, an upper-case word for a name or a choice, <int> or <float> for a number (its unit if it has one: MM).
def _flag(default: Optional[bool], *names: str, **options):
    """A flag option (``--json``, ``--adapt/--no-adapt``): it takes no value, so its help row shows none, not <bool>."""
    return typer.Option(default, *names, metavar="", **options)


@app.callback()
def _options(
    debug: bool = _flag(False, "--debug", help="On a failure, print the full traceback before the one-line message."),
) -> None:
    """Structural bootstrapping of robotic wiping in PyBullet."""
    _session.debug = debug


CATALOG_HELP = "Directory of object TOML files (default: the shipped objects/)."
SENSOR_HELP = "Effect sensor the cycle learns from: camera (head camera) or haptic (force and pose)."
SURFACE_HELP = "Table surface: wood (the kitchen table) or glass (the dirt is a faint film the camera barely sees)."
CALIBRATION_HELP = (
    "Haptic contact models from `bootstrap calibrate-haptic --out FILE`, added to the shipped ones "
    "(a tool without a model is otherwise calibrated from camera-observed trials first, where the camera sees the dirt)."
)
FEATURES_HELP = "Model inputs: paper (s, h, as learn-to-wipe) or press (s, h and the press probe's stiffness)."


def _surface(value: str) -> str:
    from bootstrap.surfaces import get_surface

    return get_surface(value).name


def _catalog(catalog: Optional[Path], *, reference: bool = False):
    """The catalog; with ``reference``, checked to hold the object every action is grounded with."""
    from bootstrap.catalog import DEFAULT_CATALOG_DIR, check_reference, load_catalog

    directory = catalog if catalog is not None else DEFAULT_CATALOG_DIR
    objects = load_catalog(directory)
    if reference:
        check_reference(objects, directory)
    return objects


def _calibration(path: Optional[Path], objects):
    """The shipped haptic calibration, with the tools of ``--haptic-calibration FILE`` added (checked against the catalog ``objects``); None without a file."""
    if path is None:
        return None
    from bootstrap.haptic.calibration import shipped_with_file

    return shipped_with_file(path, objects)


def _notify(message: str) -> None:
    print(f"bootstrap: {message}", file=sys.stderr, flush=True)


def _features(features: str) -> str:
    from bootstrap.api import check_features

    return check_features(features)


def _path(option: str, kind: str = "folder") -> Callable[[str], Path]:
    """The parser of a path option or argument (a ``kind``: folder, run folder or file): an empty value would silently mean the current directory."""

    def parse(text: str) -> Path:
        if not text:
            hint = f" (use {option} . for the current directory)" if kind.endswith("folder") else ""
            raise BadInput(f"{option} '': must name a {kind}{hint}")
        return Path(text)

    return parse


def _number(option: str, kind: type[int] | type[float], allowed: str) -> Callable[[str], int | float]:
    """The parser of a numeric option: its text as ``kind`` reads it (``int(text)``, ``float(text)``), else `BadInput`.

    ``allowed`` is what the option's own check says it may be (``SEED_ALLOWED``), so that a word where a number
    belongs is told the same range as a number out of it: ``--periods 'three': must be an integer >= 1 and <= 50``.
    """

    def parse(text: str) -> int | float:
        if not isinstance(text, str):  # the option's default
            return text
        try:
            return kind(text)
        except ValueError:
            raise BadInput(f"{option} {text!r}: must be {allowed}") from None

    return parse


def _path_option(option: str, kind: str = "folder", **options):
    """An optional path option read by `_path` (``kind`` as there); its help row shows FILE for a file, else DIR."""
    return typer.Option(None, option, parser=_path(option, kind), metavar="FILE" if kind == "file" else "DIR", **options)


_seed_option = _number("--seed", int, SEED_ALLOWED)

RUN_HELP = "Run directory (created if needed); an existing one is resumed."
GRASP_HELP = (
    "Hold the object with a seeded grasp offset in every trial (a few mm, a degree or two; unknown to the "
    "robot), as after an operator re-oriented it; off: the nominal grasp."
)


# Options several commands share (one Typer option object serves every signature that names it).
_RUN = typer.Option(..., "--run", metavar="DIR", help=RUN_HELP)
_SENSOR = typer.Option("camera", "--sensor", metavar="SENSOR", help=SENSOR_HELP)
_SURFACE = typer.Option("wood", "--surface", metavar="SURFACE", help=SURFACE_HELP)
_FEATURES = typer.Option("paper", "--features", metavar="FEATURES", help=FEATURES_HELP)
_RUN_SEED = typer.Option(0, "--seed", parser=_seed_option, help="Seed of the run, an integer >= 0 (fixed when the run is created).")
_GRASP = _flag(False, "--grasp-pose/--no-grasp-pose", help=GRASP_HELP)
_CATALOG = _path_option("--catalog", help=CATALOG_HELP)
_HAPTIC_CALIBRATION = _path_option("--haptic-calibration", "file", help=CALIBRATION_HELP)
_READ_RUN = typer.Option(..., "--run", metavar="DIR", help="Run directory to read (not modified; may be read-only).")
_PLOT_RUN = typer.Option(..., "--run", metavar="DIR", help="Run directory to read (not modified, but for the default --out DIR/plots; on a read-only run give --out).")


_run_dir = _path("--run", "run folder")
"""``--run``: a folder path; an empty one would silently mean the current directory."""


def _existing_run(run_dir: Path) -> Path:
    """``--run`` of a reader: a folder that holds a run log."""
    from bootstrap.runlog import check_run_folder

    return check_run_folder(run_dir)


def _read_run(run_dir: Path, paper3: bool):
    """``--run`` of a reader, its log opened read-only; BadInput when it is a run of the other kind.

    ``paper3``: the command reads paper-3 (``mtrnn``) runs, else learning-cycle runs.
    """
    from bootstrap.learned.keys import check_run_kind
    from bootstrap.runlog import RunLog

    log = RunLog.read(_existing_run(run_dir))
    try:
        check_run_kind(run_dir, log.config.sensor, paper3)
    except BadInput:
        log.close()
        raise
    return log


def _seed(seed: int) -> int:
    from bootstrap.seeding import check_seed

    return check_seed(seed)


def _format(fmt: str) -> str:
    from bootstrap.report.table import check_format

    return check_format(fmt)


@app.command("objects")
def objects_command(
    catalog: Optional[Path] = _CATALOG,
    as_json: bool = _flag(False, "--json", help="Print one JSON object instead of a table."),
) -> None:
    """List the object catalog: id, name, shape and height."""
    from bootstrap.catalog import DEFAULT_CATALOG_DIR
    from bootstrap.report.console import print_objects

    objects = _catalog(catalog)
    rows = [
        {"id": spec.id, "name": spec.name, "shape": spec.shape, "height_mm": spec.height_mm}
        for spec in objects.values()
    ]
    if as_json:  # the folder as given (as `sweep run --json` prints its folder), the shipped one in full
        print(json.dumps({"catalog": str(DEFAULT_CATALOG_DIR if catalog is None else catalog), "objects": rows}))
    else:
        print_objects(rows, "objects/ (shipped)" if catalog is None else _one_line(str(catalog)))


@app.command("probe")
def probe_command(
    object_id: str = typer.Argument(..., metavar="OBJECT", help="Catalog id of the object to probe."),
    gui: bool = _flag(False, "--gui", help="Open the PyBullet viewer (default: headless)."),
    catalog: Optional[Path] = _CATALOG,
    as_json: bool = _flag(False, "--json", help="Print one JSON object instead of a sentence."),
) -> None:
    """Measure OBJECT's softness and height: squeeze a deformable (FEM) copy of it between two fingertips."""
    from bootstrap.catalog import get_object

    spec = get_object(_catalog(catalog), object_id, "OBJECT")
    if gui:
        from bootstrap.sim.bullet import check_gui_available

        check_gui_available()
    from bootstrap.skills.probe import probe_object

    result = probe_object(spec, gui=gui)
    if as_json:
        print(json.dumps(result.to_dict()))
    else:
        low, high = result.grip_forces_n
        print(
            f"{result.object_id}: softness s = {result.softness_m:.4f} m "
            f"(fingertip distance at {low:g} N minus at {high:g} N), height h = {result.height_mm:.1f} mm "
            f"({result.wall_s:.1f} s)"
        )


def _positive_amplitude(value: Optional[float]) -> Optional[float]:
    if value is not None and (not math.isfinite(value) or not 0 < value <= MAX_AMPLITUDE):
        raise BadInput(f"--amplitude = {value}: must be {AMPLITUDE_ALLOWED}")
    return value


@app.command("wipe")
def wipe_command(
    object_id: str = typer.Argument(..., metavar="OBJECT", help="Catalog id of the object to wipe with."),
    amplitude: Optional[float] = typer.Option(
        None, "--amplitude", parser=_number("--amplitude", float, AMPLITUDE_ALLOWED), help=f"Starting amplitude a0 of the wiping DMP, > 0 and <= {MAX_AMPLITUDE:g} (default 1.0, the reference sponge's)."
    ),
    adapt: bool = _flag(
        True, "--adapt/--no-adapt", help="Explore the amplitude online by the force rule, eq. (5)."
    ),
    periods: int = typer.Option(
        6, "--periods", parser=_number("--periods", int, PERIODS_ALLOWED),
        help=f"Number of wiping periods, 1 to {MAX_PERIODS}; with the camera, the most: eq. (1) may stop earlier.",
    ),
    seed: int = typer.Option(0, "--seed", parser=_seed_option, help="Seed of everything random (dirt patch, sensor noise), an integer >= 0."),
    gui: bool = _flag(False, "--gui", help="Open the PyBullet viewer (default: headless)."),
    frames: Optional[Path] = _path_option(
        "--frames", help="Directory to save the head camera's PNG into, once per period (created if needed)."
    ),
    video: Optional[Path] = _path_option("--video", "file", help="Write the trial as seen by the head camera to FILE.mp4."),
    camera: Optional[bool] = _flag(
        None,
        "--camera/--no-camera",
        help=(
            "Measure the dirt level with the head camera (eqs. 20-21) and stop when it converges (eq. 1, from "
            "the third period); --no-camera runs all --periods without it (faster). Default: on for wood, off "
            "for glass, whose faint film the camera cannot see."
        ),
        show_default=False,
    ),
    surface: str = _SURFACE,
    catalog: Optional[Path] = _CATALOG,
    haptic_calibration: Optional[Path] = _HAPTIC_CALIBRATION,
    as_json: bool = _flag(False, "--json", help="Print one JSON object with the trial's figures."),
) -> None:
    """Run one wiping experiment: ground the action with the reference sponge, then wipe with OBJECT."""
    from bootstrap.catalog import get_object

    _positive_amplitude(amplitude)
    if not 1 <= periods <= MAX_PERIODS:
        raise BadInput(f"--periods = {periods}: must be {PERIODS_ALLOWED}")
    _seed(seed)
    _surface(surface)
    objects = _catalog(catalog, reference=True)
    spec = get_object(objects, object_id, "OBJECT")
    if gui:
        from bootstrap.sim.bullet import check_gui_available

        check_gui_available()
    from bootstrap.files import check_output_dir, check_video_path

    frames_dir = None if frames is None else check_output_dir("--frames", frames)
    video_path = None if video is None else check_video_path(video)
    from bootstrap.experiments.haptic_calibration import check_calibration  # the simulator, once the options are checked
    from bootstrap.experiments.wipe import WipeOptions, run_wipe
    from bootstrap.report.console import print_wipe

    from bootstrap.haptic.calibration import for_catalog

    base = for_catalog(_calibration(haptic_calibration, objects), objects)
    calibration = check_calibration(spec.id, base, surface, catalog_option(catalog))

    options = WipeOptions(
        amplitude_start=1.0 if amplitude is None else amplitude,
        adapt=adapt,
        periods=periods,
        seed=seed,
        gui=gui,
        frames_dir=frames_dir,
        video_path=video_path,
        camera=camera,
        surface=surface,
    )
    result = run_wipe(spec, objects, options, calibration=calibration, notify=_notify, catalog_option=catalog_option(catalog))
    if as_json:
        print(json.dumps(result.to_dict()))
    else:
        print_wipe(result)


def _object_list(text: Optional[str], catalog) -> list[str]:
    from bootstrap.cycle.results import campaign_objects

    if text is None:
        return campaign_objects(catalog, None)
    return campaign_objects(catalog, _comma_items("--objects", text, "catalog ids"), f"--objects {text!r}")


def _comma_items(option: str, text: str, what: str) -> list[str]:
    """A comma-separated option's items, stripped; none of them may be empty (``a,,b`` is a typo, not two items)."""
    items = [part.strip() for part in text.split(",")]
    if not all(items):
        raise BadInput(f"{option} {text!r}: give a comma-separated list of {what}, with no empty item")
    return items


def _campaign(
    run: str,
    pick: Callable[[dict], list[str]],
    sensor: str,
    surface: str,
    features: str,
    seed: int,
    grasp_pose: bool,
    catalog: Optional[Path],
    haptic_calibration: Optional[Path],
    progress: bool,
) -> dict:
    """`cycle` and `campaign`: check the options in order, then run the objects ``pick(catalog)`` names.

    Every option is checked before the simulator is imported; returns the
    `bootstrap.api.run_campaign` summary (run, rows, wall_s, sim_s, physics_steps).
    """
    _seed(seed)
    run_dir = _run_dir(run)
    from bootstrap.api import check_campaign_options, run_campaign

    check_campaign_options(sensor, surface, features)
    objects = _catalog(catalog, reference=True)
    ids = pick(objects)
    calibration = _calibration(haptic_calibration, objects)
    return run_campaign(  # imports the simulator, now that the options are checked
        run_dir, ids, sensor, surface, seed, catalog, grasp_pose, features=features, haptic_calibration=calibration,
        catalog_option=catalog_option(catalog), progress=progress,
    )


@app.command("cycle")
def cycle_command(
    object_id: str = typer.Argument(..., metavar="OBJECT", help="Catalog id of the object of this iteration."),
    run: str = _RUN,
    sensor: str = _SENSOR,
    surface: str = _SURFACE,
    features: str = _FEATURES,
    seed: int = _RUN_SEED,
    grasp_pose: bool = _GRASP,
    catalog: Optional[Path] = _CATALOG,
    haptic_calibration: Optional[Path] = _HAPTIC_CALIBRATION,
    as_json: bool = _flag(False, "--json", help="Print the object's row as one JSON object."),
) -> None:
    """Run one iteration of the learning cycle for OBJECT (explore, haptic calibration of a new tool, experiment, ground, model, execution).

    If OBJECT is already done in the run, print its row and do nothing.
    """
    _session.resumable = True  # an interrupt from here on: running it again resumes
    from bootstrap.catalog import get_object

    summary = _campaign(
        run, lambda objects: [get_object(objects, object_id, "OBJECT").id], sensor, surface, features, seed, grasp_pose,
        catalog, haptic_calibration, progress=False,
    )
    from bootstrap.cycle.results import TABLE_COLUMNS
    from bootstrap.report.table import format_table

    row = summary["rows"][0]
    print(json.dumps(row) if as_json else format_table([row], TABLE_COLUMNS, "markdown"))


@app.command("campaign")
def campaign_command(
    run: str = _RUN,
    objects_text: Optional[str] = typer.Option(
        None, "--objects", metavar="OBJECT,...", help="Comma-separated catalog ids, in order (default: the 12 of Table I, sponge_s first)."
    ),
    sensor: str = _SENSOR,
    surface: str = _SURFACE,
    features: str = _FEATURES,
    seed: int = _RUN_SEED,
    grasp_pose: bool = _GRASP,
    catalog: Optional[Path] = _CATALOG,
    haptic_calibration: Optional[Path] = _HAPTIC_CALIBRATION,
    as_json: bool = _flag(False, "--json", help="Print run, rows, wall_s, sim_s and physics_steps as one JSON object (no progress bar)."),
) -> None:
    """Run the learning cycle over a list of objects; running it again on the same --run resumes."""
    _session.resumable = True  # an interrupt from here on: running it again resumes
    summary = _campaign(
        run, lambda objects: _object_list(objects_text, objects), sensor, surface, features, seed, grasp_pose,
        catalog, haptic_calibration, progress=not as_json,
    )
    from bootstrap.cycle.results import TABLE_COLUMNS
    from bootstrap.report.table import format_table

    if as_json:
        print(json.dumps(summary))
    else:
        print(format_table(summary["rows"], TABLE_COLUMNS, "markdown"))


@app.command("table")
def table_command(
    run: str = _READ_RUN,
    fmt: str = typer.Option("markdown", "--format", metavar="FORMAT", help="markdown, csv, latex or json."),
) -> None:
    """Print the results table (Table I and more) of a run from its log."""
    run_dir = _run_dir(run)
    from bootstrap.cycle.results import TABLE_COLUMNS, missing_note, table_rows
    from bootstrap.report.table import format_table

    _format(fmt)
    with _read_run(run_dir, paper3=False) as log, log.decoding():
        rows = table_rows(log)
        note = missing_note(log)
    print(format_table(rows, TABLE_COLUMNS, fmt))
    if note:
        _notify(note)


@app.command("plot")
def plot_command(
    run: str = _PLOT_RUN,
    out: Optional[Path] = _path_option("--out", help="Directory for the PNGs (default: DIR/plots)."),
) -> None:
    """Write the run's figures: force and dirt per phase (Fig. 5), predictions against measurements, dirt fields."""
    run_dir = _run_dir(run)
    from bootstrap.cycle.results import missing_note

    with _read_run(run_dir, paper3=False) as log:
        note = missing_note(log)
    from bootstrap.files import check_output_dir
    from bootstrap.report.plots import plot_run

    target = check_output_dir("--out", out if out is not None else run_dir / "plots")
    for path in plot_run(run_dir, target):
        print(path)
    if note:
        _notify(note)


@app.command("evaluate")
def evaluate_command(
    run: str = _READ_RUN,
    features: Optional[str] = typer.Option(
        None, "--features", metavar="FEATURES", help="Model inputs to evaluate with: paper or press (default: the run's own)."
    ),
    as_json: bool = _flag(False, "--json", help="Print rows and summary as one JSON object."),
) -> None:
    """Out-of-sample accuracy of a run's models: per object the sequential prediction, leave-one-object-out and in-sample re-estimate, next to a and d."""
    run_dir = _run_dir(run)
    if features is not None:
        _features(features)
    from bootstrap.cycle.evaluation import evaluate_run
    from bootstrap.cycle.results import missing_note
    from bootstrap.report.evaluation import evaluation_text

    with _read_run(run_dir, paper3=False) as log, log.decoding():
        evaluation = evaluate_run(log, features)
        note = missing_note(log)
    print(json.dumps(evaluation.to_dict()) if as_json else evaluation_text(evaluation))
    if note:
        _notify(note)


@app.command("haptic")
def haptic_command(
    task: str = typer.Argument(..., metavar="TASK", help="absorb, collect or skim."),
    tool: str = typer.Option(REFERENCE_OBJECT, "--tool", metavar="OBJECT", help="Catalog id of the tool the arm holds."),
    push: int = typer.Option(0, "--push", parser=_number("--push", int, PUSHES_ALLOWED), help=f"External pushes on the arm during the motion, like a person's (0-{MAX_PUSHES})."),
    seed: int = typer.Option(0, "--seed", parser=_seed_option, help="Seed of everything random (chippings, pushes, particles, sensor noise), an integer >= 0."),
    as_json: bool = _flag(False, "--json", help="Print one JSON object with the figures."),
    plot: Optional[Path] = _path_option(
        "--plot", help="Directory for the force/height trace and the particle maps (created if needed)."
    ),
    catalog: Optional[Path] = _CATALOG,
    haptic_calibration: Optional[Path] = _HAPTIC_CALIBRATION,
) -> None:
    """Haptic effect inference in a physical scene: wipe, get pushed, estimate, recover, compare with the truth.

    collect and skim push a few hundred glass chippings on a board, absorb takes up the dirt patch; the estimate reads only TCP poses and wrist forces.
    """
    from bootstrap.catalog import get_object
    from bootstrap.experiments.haptic_scenarios import HapticOptions, check_options, haptic_calibration_for, run_haptic_task
    from bootstrap.files import check_output_dir, make_output_dir
    from bootstrap.report.haptic_plots import plot_haptic, print_haptic

    options = HapticOptions(task=task, pushes=push, seed=seed)
    check_options(options)
    plot_dir = None if plot is None else check_output_dir("--plot", plot)
    objects = _catalog(catalog)
    spec = get_object(objects, tool, "--tool")
    from bootstrap.haptic.calibration import for_catalog

    base = for_catalog(_calibration(haptic_calibration, objects), objects)
    if plot_dir is not None:
        make_output_dir("--plot", plot_dir)  # a folder that cannot be made fails before the scenario
    calibration = haptic_calibration_for(spec, objects, options, base, _notify, catalog_dir=catalog)
    result = run_haptic_task(spec, options, calibration=calibration)
    plots = [] if plot_dir is None else plot_haptic(result, plot_dir)
    if as_json:
        print(json.dumps(result.to_dict()))
    else:
        print_haptic(result, plots)


@app.command("calibrate-haptic")
def calibrate_haptic_command(
    object_id: str = typer.Argument(..., metavar="OBJECT", help="Catalog id of the tool to calibrate."),
    out: Optional[Path] = _path_option("--out", "file", help="Write the calibration to FILE (JSON) for --haptic-calibration (default: only print it)."),
    seed: int = typer.Option(1000, "--seed", parser=_seed_option, help="Seed of the calibration trials, an integer >= 0 (the shipped calibration's is 1000)."),
    catalog: Optional[Path] = _CATALOG,
    as_json: bool = _flag(False, "--json", help="Print the calibration as one JSON object."),
) -> None:
    """Calibrate OBJECT's haptic contact model from trials the head camera observes (wood table, 1, 3 and 6 periods).

    The camera's dirt level with the arm parked out of view, against the estimator's, sets mu, f_max and (for a sphere) its footprint; the ground truth is never read.
    """
    from bootstrap.catalog import get_object
    from bootstrap.files import check_output_file, write_atomically

    _seed(seed)
    path = None if out is None else check_output_file("--out", out)
    objects = _catalog(catalog, reference=True)
    spec = get_object(objects, object_id, "OBJECT")
    from bootstrap.experiments.haptic_calibration import calibrate_object  # the simulator, once the options are checked

    calibration = calibrate_object(spec, objects, seed)
    if path is not None:
        write_atomically(path, (json.dumps(calibration.to_dict(), indent=1, sort_keys=True) + "\n").encode())
    if as_json:
        print(json.dumps(calibration.to_dict(), sort_keys=True))
    else:
        model, fit = calibration.models[spec.id], calibration.provenance["fits"][spec.id]
        share = calibration.sphere_indentation_share.get(spec.id)
        camera = " ".join(f"{p}p:{end / start:.3f}" for p, start, end in fit["camera"])
        print(
            f"{spec.id}: mu {model.mu:.2f}, sigma {model.sigma:g}, f_max {model.f_max_n:g} N"
            + ("" if share is None else f", indentation {share:g} of the radius")
            + f"; rms {fit['rms_remaining']:.3f} against the camera's d/d0 {camera}"
            + ("" if path is None else f"; wrote {path}")
        )


# ---------------------------------------------------------------- mtrnn (paper 3)
# The learned policy for wiping 3D objects: CAE + MTRNN from image, touch and joints.

mtrnn_app = _Typer(
    help=(
        "Wipe 3D objects with a learned policy (CAE + MTRNN, paper 3): collect, train, experiments 1 and 2 (run), "
        "their tables and figures, and fresh placements (evaluate)."
    ),
    no_args_is_help=True,
)
app.add_typer(mtrnn_app, name="mtrnn")

TORCH_INSTALL = "pip install torch==2.13.0 && pip install -e '.[learned]'"
TARGETS_HELP = "Directory of 3D target TOML files (default: the shipped objects/targets/)."


@contextmanager
def _pooled_runs(texts: list[str]) -> Iterator[list]:
    """The paper-3 runs of repeated ``--run`` options, opened read-only and checked to be one study (`check_poolable`)."""
    from bootstrap.learned.results import check_poolable

    folders = [_run_dir(text) for text in texts]
    logs = []
    try:
        for folder in folders:
            logs.append(_read_run(folder, paper3=True))
        check_poolable(logs, [str(folder) for folder in folders])
        yield logs
    finally:
        for log in logs:
            log.close()


def _need_torch(what: str = "mtrnn") -> None:
    """BadInput naming ``what`` and the install command when PyTorch is not installed."""
    import importlib.util

    if importlib.util.find_spec("torch") is None:
        raise BadInput(f"{what}: PyTorch is not installed; install the learned extra: {TORCH_INSTALL}")


@mtrnn_app.command("run")
def mtrnn_run_command(
    run: str = _RUN,
    targets: Optional[Path] = _path_option("--targets", help=TARGETS_HELP),
    seed: int = typer.Option(0, "--seed", parser=_seed_option, help="Seed of the run, an integer >= 0 (fixed when the run is created)."),
    preset: str = typer.Option("paper", "--preset", metavar="PRESET", help="paper (8 demonstrations per object, 3 restarts of 2,000 iterations, 3 and 6 trials per target in experiments 1 and 2; about 15 min) or quick (2 demonstrations per object, one restart of 250 iterations, one trial per target: a check that the run works, about a minute)."),
    as_json: bool = _flag(False, "--json", help="Print stage times, peak memory, Tables IV and V and the paired differences as one JSON object."),
) -> None:
    """Collect demonstrations, train the CAE and the three MTRNNs, run experiments 1 and 2; running it again resumes."""
    _need_torch()
    from bootstrap.report.mtrnn_report import mtrnn_run
    from bootstrap.targets import DEFAULT_TARGETS_DIR, load_targets

    run_dir = _run_dir(run)
    specs = load_targets(targets if targets is not None else DEFAULT_TARGETS_DIR)
    _session.resumable = True  # an interrupt from here on: running it again resumes
    print(mtrnn_run(run_dir, specs, seed, preset, as_json))


@mtrnn_app.command("table")
def mtrnn_table_command(
    run: list[str] = typer.Option(
        ..., "--run", metavar="DIR",
        help="Run directory to read (not modified); give --run several times to pool the trials of runs that differ only in their seed.",
    ),
    fmt: str = typer.Option("markdown", "--format", metavar="FORMAT", help="markdown, csv, latex or json."),
    table: str = typer.Option(
        "all", "--table", metavar="TABLE", help="iv, v, diff (the paired differences: the full model minus each method, per run and over the runs with a 95 % t-interval) or all (in csv and latex each follows a comment line naming it).",
    ),
) -> None:
    """Print Table IV (experiment 1) and Table V (experiment 2): success rates per side, beside the paper's; then the paired differences."""
    from bootstrap.report.mtrnn_report import check_table, mtrnn_tables, tables_note

    _format(fmt)
    check_table(table)
    with _pooled_runs(run) as logs, logs[0].decoding():
        print(mtrnn_tables(logs, fmt, table))
        note = tables_note(logs, run)
    if note:
        _notify(note)


@mtrnn_app.command("plot")
def mtrnn_plot_command(
    run: str = _PLOT_RUN,
    out: Optional[Path] = _path_option("--out", help="Directory for the figures (default: DIR/plots)."),
    video: bool = _flag(False, "--video", help="Also write a short video of one trial (experiment 1, first trial on the first untrained target)."),
    cae: bool = _flag(
        False, "--cae",
        help="Also draw what the CAE makes of each target's frames (cae.png: a demonstration of each training target, experiment 1's first trial of each untrained one, with the reconstruction error). Needs the learned extra.",
    ),
) -> None:
    """Write the figures: Cs PCA at step 20 (Fig. 8), joints against the nearest demonstration (Fig. 10), tactile traces (Fig. 11), loss curves; with --cae the CAE's reconstructions."""
    from bootstrap.files import check_output_dir
    from bootstrap.report.mtrnn_plots import plot_mtrnn_run

    if cae:
        _need_torch("--cae")
    run_dir = _run_dir(run)
    log = _read_run(run_dir, paper3=True)
    try:
        target = check_output_dir("--out", out if out is not None else run_dir / "plots")
        with log.decoding():
            paths = plot_mtrnn_run(log, target, video, cae)
        for path in paths:
            print(path)
    finally:
        log.close()

@mtrnn_app.command("evaluate")
def mtrnn_evaluate_command(
    run: list[str] = typer.Option(
        ..., "--run", metavar="DIR",
        help="Run directory to read (not modified; its models trained); give --run several times to pool runs that differ only in their seed.",
    ),
    targets: Optional[Path] = _path_option("--targets", help="The 3D target directory the runs were made with (default: the shipped objects/targets/)."),
    untrained: Optional[Path] = _path_option(
        "--untrained",
        help="Targets of your own (*.toml, any role) to meet in place of the runs' untrained targets: objects no part of the run has seen.",
    ),
    jitter_mm: Optional[float] = typer.Option(
        None, "--jitter-mm", metavar="MM", parser=_number("--jitter-mm", float, JITTER_ALLOWED),
        help=f"Placements within +-MM in x and y, 0-{MAX_EVALUATION_JITTER_M * 1000:g} (default: the run's own, 5 for the presets: a fresh sample of its experiments).",
    ),
    trials: Optional[int] = typer.Option(
        None, "--trials", parser=_number("--trials", int, TRIALS_ALLOWED), help=f"Trials per target, 1-{MAX_EVALUATION_TRIALS} (default: the run's experiment 2 trials on training targets, experiment 1's on untrained ones).",
    ),
    methods: Optional[str] = typer.Option(
        None, "--methods", metavar="METHOD,...", help="Comma-separated methods (default: all): image_tactile_joint, image_joint, tactile_joint, teacher, replay.",
    ),
    only: Optional[str] = typer.Option(
        None, "--only", metavar="SET",
        help="Meet one set of targets alone: training or untrained (default: both; the placements are the same either way).",
    ),
    fmt: str = typer.Option("markdown", "--format", metavar="FORMAT", help="markdown, csv, latex or json (json: every side and placement)."),
) -> None:
    """Wipe every target, training and untrained, with each kept model and baseline at fresh placements: how far the policy carries beyond where it was taught."""
    _need_torch()
    from bootstrap.learned.keys import EXP2_METHODS
    from bootstrap.report.mtrnn_report import mtrnn_evaluate
    from bootstrap.targets import DEFAULT_TARGETS_DIR, load_targets, read_targets

    _format(fmt)
    chosen = EXP2_METHODS if methods is None else tuple(m.strip() for m in methods.split(","))
    specs = load_targets(targets if targets is not None else DEFAULT_TARGETS_DIR)
    new = None if untrained is None else read_targets(untrained, "--untrained")
    with _pooled_runs(run) as logs:
        print(mtrnn_evaluate(logs, specs, jitter_mm, trials, chosen, fmt, new, only))

# ------------------------------------------------------------ end of mtrnn


sweep_app = _Typer(
    help="Sweeps: many campaigns over a grid of seeds and settings (local process pool or Ray), resumable, aggregated over seeds.",
    no_args_is_help=True,
)
app.add_typer(sweep_app, name="sweep")

SWEEP_DIR_HELP = "The sweep's folder (its manifest and one run folder per point)."
BY_HELP = "Comma-separated settings that make a condition (default: the grid's keys other than seed)."


def _by(text: Optional[str]) -> Optional[list[str]]:
    if text is None:
        return None
    return _comma_items("--by", text, "the sweep's settings")


@sweep_app.command("init")
def sweep_init_command(file: Path = typer.Argument(..., parser=_path("FILE", "file"), metavar="FILE", help="The spec file to write (must not exist).")) -> None:
    """Write a commented example sweep specification to FILE."""
    from bootstrap.sweep.spec import write_example

    print(write_example(file))


@sweep_app.command("run")
def sweep_run_command(
    spec: Path = typer.Argument(..., parser=_path("SPEC", "file"), metavar="SPEC", help="The sweep specification (TOML; see `sweep init`)."),
    out: str = typer.Option(..., "--out", metavar="DIR", help="The sweep's folder (created; an existing one is resumed)."),
    engine: str = typer.Option("local", "--engine", metavar="ENGINE", help="local (a process pool on this machine) or ray (needs the cluster extra of the package)."),
    workers: Optional[int] = typer.Option(None, "--workers", parser=_number("--workers", int, WORKERS_ALLOWED), help="Campaigns at a time (default: the number of cores)."),
    address: Optional[str] = typer.Option(None, "--address", metavar="ADDRESS", help="With --engine ray: join this Ray cluster (e.g. HEAD:6379)."),
    as_json: bool = _flag(False, "--json", help="Print the final status as one JSON object (no progress bar)."),
) -> None:
    """Run every point of SPEC (one campaign each) in --out; running it again resumes. Exit 1 if a point failed."""
    _session.resumable = True  # an interrupt from here on: running it again resumes
    from bootstrap.api import run_sweep
    from bootstrap.report.console import print_sweep_status

    status = run_sweep(spec, _path("--out")(out), engine, workers, address, progress=not as_json).to_dict()
    if as_json:
        print(json.dumps(status))
    else:
        print_sweep_status(status)
    if status["counts"]["failed"]:
        print(f"bootstrap: {status['counts']['failed']} point(s) failed; see `bootstrap sweep status {out}`", file=sys.stderr)
        sys.exit(1)


@sweep_app.command("status")
def sweep_status_command(
    sweep_dir: str = typer.Argument(..., metavar="DIR", help=SWEEP_DIR_HELP),
    as_json: bool = _flag(False, "--json", help="Print one JSON object: sweep, counts, points."),
) -> None:
    """Every point's status: done, failed (with its reason), running or pending, from the run logs."""
    from bootstrap.api import sweep_status
    from bootstrap.report.console import print_sweep_status

    status = sweep_status(_path("DIR")(sweep_dir)).to_dict()
    if as_json:
        print(json.dumps(status))
    else:
        print_sweep_status(status)


@sweep_app.command("table")
def sweep_table_command(
    sweep_dir: str = typer.Argument(..., metavar="DIR", help=SWEEP_DIR_HELP),
    by: Optional[str] = typer.Option(None, "--by", metavar="KEY,...", help=BY_HELP),
    fmt: str = typer.Option("markdown", "--format", metavar="FORMAT", help="markdown, csv, latex or json."),
) -> None:
    """Per condition and object: n, mean, sd and 95 % t-interval of a, a_hat, d, d_hat, d_truth; per condition: summaries."""
    from bootstrap.api import sweep_status, sweep_tables
    from bootstrap.sweep.aggregate import format_sweep_table

    _format(fmt)
    folder = _path("DIR")(sweep_dir)
    objects, conditions = sweep_tables(folder, _by(by))
    print(format_sweep_table(objects, conditions, fmt))
    note = sweep_status(folder).incomplete_note()
    if note:
        _notify(note)


@sweep_app.command("plot")
def sweep_plot_command(
    sweep_dir: str = typer.Argument(..., metavar="DIR", help=SWEEP_DIR_HELP),
    by: Optional[str] = typer.Option(None, "--by", metavar="KEY,...", help=BY_HELP),
    out: Optional[Path] = _path_option("--out", help="Directory for the PNGs (default: DIR/plots)."),
) -> None:
    """Write the sweep's figures with error bars: amplitude and dirt per object per condition, the learning curve."""
    from bootstrap.api import plot_sweep, sweep_status
    from bootstrap.files import check_output_dir

    folder = _path("DIR")(sweep_dir)
    target = check_output_dir("--out", out if out is not None else folder / "plots")
    for path in plot_sweep(folder, target, _by(by)):
        print(path)
    note = sweep_status(folder).incomplete_note()
    if note:
        _notify(note)


def _offending_value(args: list[str], param: object) -> Optional[str]:
    """The command-line token given for ``param`` (for messages that do not quote it)."""
    for name in getattr(param, "opts", None) or []:
        for i, token in enumerate(args):
            if token == name and i + 1 < len(args):
                return args[i + 1]
            if token.startswith(name + "="):
                return token[len(name) + 1 :]
    return None


def _one_line(text: str) -> str:
    """``text`` on one line: newlines, escape codes and other control characters shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _message(error: BaseException) -> str:
    """The one line a failure gives (after ``bootstrap: ``)."""
    if isinstance(error, BootstrapError):
        return str(error)
    if isinstance(error, OSError) and error.strerror:
        return f"{error.filename}: {error.strerror}" if error.filename else error.strerror
    if isinstance(error, sqlite3.Error):
        return f"SQLite: {error}"
    if isinstance(error, MemoryError):
        return "out of memory"
    return f"internal error: {type(error).__name__}: {error} (bootstrap --debug ... shows the traceback)"


def _fail(error: BaseException, code: int) -> None:
    if _session.debug:
        traceback.print_exception(error)
    print(f"bootstrap: {_one_line(_message(error))}", file=sys.stderr)
    sys.exit(code)


PIPE_CLOSED = 128 + signal.SIGPIPE
"""Exit code when the reader of stdout closed it early (``bootstrap table ... | head``): what a shell
reports for a tool that SIGPIPE stopped.  No message: the reader has what it wanted."""


def _pipe_closed() -> None:
    """Exit `PIPE_CLOSED` quietly, stdout pointed at /dev/null so that the interpreter's last flush cannot fail."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    sys.exit(PIPE_CLOSED)


def _interrupt(signum: int, frame: object) -> None:
    """SIGTERM as SIGINT: unwind (closing the run and releasing its lease), then exit 130.

    A second SIGTERM while unwinding kills at once (the kernel still frees the run).
    """
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    raise KeyboardInterrupt


def main(argv: Optional[list[str]] = None) -> None:
    """Entry point: run the app and map every outcome to its exit code (0, 1, 2, 130, 141) and one line."""
    args = sys.argv[1:] if argv is None else argv
    _session.debug = _session.resumable = False
    handles_signals = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if handles_signals else None
    try:
        code = app(args=args, prog_name="bootstrap", standalone_mode=False)
        sys.stdout.flush()  # a reader that closed the pipe early shows here, not at the interpreter's exit
    except SystemExit as exit_:
        if isinstance(exit_.__context__, BrokenPipeError):  # Click's own answer to a closed pipe: exit 1, silent
            _pipe_closed()
        raise
    except BrokenPipeError:
        _pipe_closed()
    except NoArgsIsHelpError:
        sys.exit(2)  # Typer has printed the help already
    except UsageError as error:
        message = error.format_message().replace("\n", " ")
        value = _offending_value(args, getattr(error, "param", None))
        if value is not None and repr(value) not in message:
            message = f"{message} (got {value!r})"
        print(f"bootstrap: {_one_line(message)}", file=sys.stderr)
        sys.exit(2)
    except (Abort, KeyboardInterrupt):
        code = 130
    except BadInput as error:
        _fail(error, 2)
    except Exception as error:  # one line for everything, never a traceback (see --debug)
        _fail(error, 1)
    finally:
        if handles_signals:
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
    if code == 130:  # Typer turns KeyboardInterrupt into this return value
        resume = "; run it again to resume" if _session.resumable else ""
        print(f"bootstrap: interrupted{resume}", file=sys.stderr)
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
