"""The command line: catalog listing and bad input (exit 2, one line, no traceback, nothing written)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import run_process

ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, str(ROOT / "cli.py")]

GOOD = """name = "test can"
shape = "cylinder"
size_mm = [66.0, 86.0]
mass_kg = 0.05
youngs_modulus_pa = 1.2e5
poisson_ratio = 0.3
friction = 0.3
cleaning_efficacy = 0.15
"""


def assert_bad_input(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stdout == ""
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def test_objects_json_lists_the_catalog(tmp_path, run):
    """`objects --json` lists the 12 Table I objects with id, name, shape and height."""
    result = run(["objects", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    rows = json.loads(result.stdout)["objects"]
    assert len(rows) == 12
    assert {"id", "name", "shape", "height_mm"} <= set(rows[0])
    assert {r["id"]: r["height_mm"] for r in rows}["sponge_s"] == 79.0


def test_objects_names_the_catalog_it_lists(tmp_path, run):
    """`objects` says which folder it listed: the shipped one by default, the --catalog DIR given otherwise (JSON: as given, the shipped one in full)."""
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "can.toml").write_text(GOOD)
    assert "Object catalog objects/ (shipped)" in run(["objects"], tmp_path).stdout
    assert "Object catalog mine" in run(["objects", "--catalog", "mine"], tmp_path).stdout
    assert json.loads(run(["objects", "--json", "--catalog", "mine"], tmp_path).stdout)["catalog"] == "mine"


def test_objects_table_is_readable(tmp_path, run):
    """Without --json, `objects` prints a table naming every object."""
    result = run(["objects"], tmp_path)
    assert result.returncode == 0
    assert "styrofoam_ball" in result.stdout and "sphere" in result.stdout


def test_objects_table_shows_a_long_id_whole(tmp_path, run):
    """`objects` wraps a 100-character id over lines instead of cutting it: it is what the user types next."""
    catalog = tmp_path / "catalog"
    catalog.mkdir()
    long_id = "w" * 90 + "_long_id_1"
    (catalog / f"{long_id}.toml").write_text(GOOD)
    result = run(["objects", "--catalog", str(catalog)], tmp_path)
    assert result.returncode == 0, result.stderr
    cells = [line.split("\u2502")[1].strip() for line in result.stdout.splitlines() if line.count("\u2502") > 2]
    assert long_id in "".join(cell for cell in cells if cell != "id")
    assert "\u2026" not in result.stdout


def test_unknown_object_suggests_close_names(tmp_path):
    """An unknown object exits 2 and suggests the close ids (as a real process: no traceback)."""
    result = run_process(["wipe", "sponge_x"], tmp_path)
    assert_bad_input(result, "sponge_x", "sponge_s")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text", ["", ",", "sponge_s,,foam", "sponge_s,", " , foam"])
def test_campaign_objects_with_an_empty_item_are_refused(tmp_path, text):
    """`campaign --objects` with no id or an empty item (a typo such as ``a,,b``) exits 2 before any run is made."""
    result = run_process(["campaign", "--run", "r", "--objects", text], tmp_path)
    assert_bad_input(result, f"--objects {text!r}", "comma-separated list of catalog ids")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--amplitude", "0"], ["--amplitude", "0"]),
        (["--amplitude", "-1.5"], ["--amplitude", "-1.5"]),
        (["--amplitude", "nan"], ["--amplitude", "nan"]),
        (["--amplitude", "inf"], ["--amplitude", "inf"]),
        (["--amplitude", "1e300"], ["--amplitude", "1e+300", "<= 5"]),
        (["--periods", "0"], ["--periods", "0", ">= 1"]),
        (["--periods", "two"], ["two"]),
        (["--seed", "-3"], ["--seed", "-3"]),
        (["--colour", "red"], ["--colour"]),
        (["--gui"], ["--gui", "DISPLAY"]),
        (["--surface", "marble"], ["--surface", "marble", "wood, glass"]),
    ],
)
def test_bad_wipe_options(tmp_path, run, monkeypatch, args, fragments):
    """Each bad option exits 2 with one line naming the option and the value."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert_bad_input(run(["wipe", "sponge_s", *args], tmp_path), *fragments)
    assert list(tmp_path.iterdir()) == []


def _catalog_with(tmp_path: Path, text: str, name: str = "can") -> Path:
    catalog = tmp_path / "catalog"
    catalog.mkdir()
    (catalog / f"{name}.toml").write_text(text)
    return catalog


def _replace(key: str, value: str) -> str:
    lines = [line if not line.startswith(f"{key} =") else f"{key} = {value}" for line in GOOD.splitlines()]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "text, fragments",
    [
        (GOOD.replace('friction = 0.3\n', ''), ["friction", "missing"]),
        (GOOD + "colour = \"red\"\n", ["colour"]),
        (_replace("mass_kg", '"light"'), ["mass_kg", "light"]),
        (_replace("size_mm", "[66.0, -5.0]"), ["size_mm[1]", "-5.0", "> 0"]),
        (_replace("size_mm", "[66.0]"), ["size_mm", "cylinder"]),
        (_replace("shape", '"tube"').replace("[66.0, 86.0]", "[40.0, 60.0, 90.0]"), ["inner"]),
        (_replace("poisson_ratio", "0.5"), ["poisson_ratio", "0.5"]),
        (_replace("cleaning_efficacy", "1.5"), ["cleaning_efficacy", "1.5"]),
        (_replace("size_mm", "[66.0, 200.0]"), ["200.0", "50", "150"]),
        (GOOD.replace("mass_kg = 0.05", "mass_kg = = 0.05"), ["can.toml"]),
    ],
    ids=["missing", "unknown", "type", "negative", "arity", "inner", "poisson", "efficacy", "height", "toml"],
)
def test_bad_catalog_files(tmp_path, run, text, fragments):
    """A bad catalog file exits 2 with one line naming the file, the key and the value."""
    catalog = _catalog_with(tmp_path, text)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    result = run(["wipe", "can", "--catalog", str(catalog)], tmp_path)
    assert_bad_input(result, "can.toml", *fragments)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    assert (catalog / "can.toml").read_text() == text


def test_missing_catalog_directory(tmp_path, run):
    """A --catalog that does not exist exits 2 naming the option."""
    assert_bad_input(run(["objects", "--catalog", str(tmp_path / "nowhere")], tmp_path), "--catalog")


def test_probe_json_has_the_issue_keys(tmp_path, run):
    """`probe --json` prints object, softness_m, height_mm, grip_forces_n and wall_s."""
    result = run(["probe", "sponge_s", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data) == {"object", "softness_m", "height_mm", "grip_forces_n", "wall_s"}
    assert data["object"] == "sponge_s" and data["softness_m"] > 0
    assert list(tmp_path.iterdir()) == []


def test_probe_unknown_object(tmp_path, run):
    """`probe` of an unknown object exits 2 with suggestions."""
    assert_bad_input(run(["probe", "metal_cann"], tmp_path), "metal_cann", "metal_can")


def _existing_file(folder: Path) -> Path:
    path = folder / "afile"
    path.write_text("x")
    return path


@pytest.mark.parametrize(
    "option, make, fragment",
    [
        ("--frames", _existing_file, "not a directory"),
        ("--video", lambda d: d / "clip.avi", "must end in .mp4"),
        ("--video", lambda d: d / "missing" / "clip.mp4", "does not exist"),
        ("--video", lambda d: _existing_file(d) / "clip.mp4", "afile is not a directory"),
    ],
)
def test_bad_media_options(tmp_path, run, option, make, fragment):
    """A --frames path that is a file, or a --video that is not .mp4 or has no directory, exits 2."""
    path = make(tmp_path)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert_bad_input(run(["wipe", "sponge_s", option, str(path)], tmp_path), option, fragment)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


@pytest.mark.slow
def test_frames_and_video_are_written(tmp_path):
    """--frames saves one PNG per period and --video an MP4 of head-camera frames."""
    import cv2
    import numpy as np

    from bootstrap.catalog import load_catalog
    from bootstrap.experiments.wipe import WipeOptions, run_wipe

    catalog = load_catalog()
    frames, video = tmp_path / "frames", tmp_path / "trial.mp4"
    result = run_wipe(catalog["sponge_s"], catalog, WipeOptions(periods=2, frames_dir=frames, video_path=video))
    pngs = sorted(frames.glob("*.png"))
    assert [p.name for p in pngs] == ["sponge_s_period_01.png", "sponge_s_period_02.png"]
    assert cv2.imread(str(pngs[0])).shape == (240, 320, 3)
    capture = cv2.VideoCapture(str(video))
    clip = []
    while (frame := capture.read())[0]:
        clip.append(frame[1])
    capture.release()
    clip = np.asarray(clip)
    assert clip.shape[1:] == (240, 320, 3)
    assert clip.shape[0] >= int(result.trial.sim_s * 10) - 1


def test_help_explains_commands(tmp_path):
    """`--help` lists the commands and `wipe --help` explains its options."""
    top = run_process(["--help"], tmp_path)
    assert top.returncode == 0 and "wipe" in top.stdout and "objects" in top.stdout
    wipe = run_process(["wipe", "--help"], tmp_path)
    assert wipe.returncode == 0
    for option in ("--amplitude", "--adapt", "--periods", "--seed", "--gui", "--json", "--catalog"):
        assert option in wipe.stdout


def _commands(group, path=()):
    """Every (name path, click command) under a click group, the group itself included."""
    yield path, group
    for name, command in getattr(group, "commands", {}).items():
        yield from _commands(command, (*path, name))


def test_every_help_paragraph_is_one_line_so_the_terminal_wraps_it():
    """No command's help text has a hard line break inside a paragraph (the help keeps it, and it shows mid-sentence)."""
    import typer

    sys.path.insert(0, str(ROOT))
    import cli

    found = []
    for path, command in _commands(typer.main.get_command(cli.app)):
        for paragraph in (command.help or "").strip().split("\n\n"):
            if "\n" in paragraph.strip():
                found.append(f"{' '.join(path) or 'bootstrap'}: {paragraph[:60]!r}")
    assert found == []


def test_help_states_what_the_options_accept():
    """Every --seed help says the integer range the CLI enforces, each preset is described, and an optional output
    file says what happens without it."""
    import typer

    sys.path.insert(0, str(ROOT))
    import cli
    from bootstrap.learned.run import PRESETS

    options = {
        (" ".join(path), name): parameter.help or ""
        for path, command in _commands(typer.main.get_command(cli.app))
        for parameter in command.params
        for name in getattr(parameter, "opts", [])
    }
    seeds = {command: text for (command, name), text in options.items() if name == "--seed"}
    assert len(seeds) == 6 and all(">= 0" in text for text in seeds.values()), seeds
    preset = options[("mtrnn run", "--preset")]
    assert all(f"{name} (" in preset for name in PRESETS), preset
    assert "default" in options[("calibrate-haptic", "--out")]


def test_every_option_row_of_the_help_says_what_its_value_is(tmp_path, run, monkeypatch):
    """No command's `--help` shows <bool>, <str> or <Path> for an option (a flag shows nothing, a path DIR or FILE),
    but for Typer's own --help row."""
    import re

    import typer

    import cli

    monkeypatch.setenv("COLUMNS", "250")  # wide enough that no value column is folded
    option_row = re.compile(r"^│\s*(?:\*\s+)?(--[\w-]+)")
    rows, found = 0, []
    for path, _ in _commands(typer.main.get_command(cli.app)):
        result = run([*path, "--help"], tmp_path)
        assert result.returncode == 0, result.stderr
        for line in re.sub(r"\x1b\[[0-9;]*m", "", result.stdout).splitlines():
            match = option_row.match(line)
            if match is None or match.group(1) == "--help":
                continue
            rows += 1
            if any(word in line for word in ("<bool>", "<str>", "<Path>")):
                found.append(f"{' '.join(('bootstrap', *path))}: {' '.join(line.strip('│ ').split()[:3])}")
    assert rows > 50, rows  # the rows were read at all
    assert found == []


@pytest.mark.parametrize(
    "args, fragments",
    [
        (["cycle", "sponge_s", "--sensor", "sonar"], ["--sensor", "sonar", "camera, haptic"]),
        (["campaign", "--sensor", "sonar"], ["--sensor", "sonar", "camera, haptic"]),
        (["cycle", "sponge_s", "--surface", "marble"], ["--surface", "marble", "wood, glass"]),
        (["campaign", "--surface", "marble"], ["--surface", "marble", "wood, glass"]),
    ],
)
def test_bad_cycle_and_campaign_options(tmp_path, run, args, fragments):
    """A bad sensor or surface exits 2 with one line, and no run folder is created."""
    assert_bad_input(run([*args, "--run", str(tmp_path / "r")], tmp_path), *fragments)
    assert not (tmp_path / "r").exists()


def _raise(error: BaseException):
    def fail(*args, **kwargs):
        raise error

    return fail


@pytest.mark.parametrize(
    "error, code, fragment",
    [
        (RuntimeError("stage failed"), 1, "RuntimeError: stage failed"),
        (ValueError("bad shape"), 1, "ValueError: bad shape"),
        (OSError(28, "No space left on device", "/runs/a/x.npz"), 1, "/runs/a/x.npz: No space left on device"),
        (__import__("sqlite3").OperationalError("database or disk is full"), 1, "database or disk is full"),
        (__import__("bootstrap.errors").errors.BadInput("--thing 3: must be 2"), 2, "bootstrap: --thing 3: must be 2"),
        (RuntimeError("two\nlines"), 1, "two\\nlines"),
    ],
    ids=["RuntimeError", "ValueError", "OSError", "sqlite3", "BadInput", "newline"],
)
def test_every_failure_is_one_line_and_debug_shows_the_traceback(tmp_path, run, monkeypatch, error, code, fragment):
    """Any exception reaches the user as one line (exit 2 bad input, 1 otherwise); `--debug` adds the traceback."""
    import bootstrap.catalog

    monkeypatch.setattr(bootstrap.catalog, "load_catalog", _raise(error))
    result = run(["objects"], tmp_path)
    assert result.returncode == code
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bootstrap: ") and fragment in lines[0], result.stderr
    debug = run(["--debug", "objects"], tmp_path)
    assert debug.returncode == code
    assert "Traceback" in debug.stderr and debug.stderr.strip().splitlines()[-1] == lines[0]


@pytest.mark.parametrize(
    "args, option",
    [
        (["table", "--run", "r", "--format", ""], "--format"),
        (["mtrnn", "table", "--run", "r", "--table", ""], "--table"),
        (["evaluate", "--run", "r", "--features", ""], "--features"),
        (["campaign", "--run", "r", "--sensor", ""], "--sensor"),
        (["campaign", "--run", "r", "--surface", ""], "--surface"),
        (["mtrnn", "run", "--run", "r", "--preset", ""], "--preset"),
        (["sweep", "run", "spec.toml", "--out", "r", "--engine", ""], "--engine"),
    ],
)
def test_an_empty_option_value_is_shown_quoted(tmp_path, run, args, option):
    """An empty value of a choice option is named as '' in its one line, not as nothing after the option."""
    (tmp_path / "spec.toml").write_text('[grid]\nseed = [0]\n')
    assert_bad_input(run(args, tmp_path), f"{option} '': must be one of")
    assert not (tmp_path / "r").exists()


def test_names_with_markup_are_printed_as_written(tmp_path, run):
    """An object name holding Rich markup ("[/]", "[bold]") is printed literally, not interpreted."""
    catalog = _catalog_with(tmp_path, GOOD.replace('"test can"', '"[/] [bold]can[/bold]"'))
    result = run(["objects", "--catalog", str(catalog)], tmp_path)
    assert result.returncode == 0, result.stderr
    assert "[/]" in result.stdout and "[bold]can[/bold]" in result.stdout


@pytest.mark.parametrize(
    "args",
    [
        ["plot", "--run", "r", "--out", ""],
        ["mtrnn", "plot", "--run", "r", "--out", ""],
        ["sweep", "plot", "s", "--out", ""],
        ["wipe", "sponge_s", "--frames", ""],
        ["wipe", "sponge_s", "--video", ""],
        ["haptic", "skim", "--plot", ""],
        ["campaign", "--run", "r", "--catalog", ""],
        ["mtrnn", "evaluate", "--run", "r", "--untrained", ""],
        ["sweep", "init", ""],
    ],
)
def test_an_empty_path_is_refused_not_read_as_the_current_folder(tmp_path, run, args):
    """An empty path option (which Path() reads as ".") exits 2 naming it, and nothing is written here."""
    option = args[args.index("") - 1] if args[args.index("") - 1].startswith("--") else "FILE"
    assert_bad_input(run(args, tmp_path), f"{option} ''", "must name a")
    assert list(tmp_path.iterdir()) == []


def test_a_reader_that_closed_the_pipe_ends_the_command_quietly(tmp_path):
    """Output into a closed pipe (as `bootstrap objects | head -c0`) exits 141, as a tool stopped by SIGPIPE, with no message."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)  # nobody will read: the first flush meets EPIPE
    try:
        result = subprocess.run([*CLI, "objects", "--json"], stdout=write_end, stderr=subprocess.PIPE, text=True, cwd=tmp_path, timeout=120)
    finally:
        os.close(write_end)
    assert result.returncode == 141, result.stderr
    assert result.stderr == ""


def _numeric_options() -> list[tuple[tuple[str, ...], str]]:
    """(command path, option) of every integer or number option of the CLI, read from the commands' signatures."""
    import inspect

    sys.path.insert(0, str(ROOT))
    import cli

    def commands(app, path=()):
        for info in app.registered_commands:
            yield (*path, info.name), info.callback
        for group in app.registered_groups:
            yield from commands(group.typer_instance, (*path, group.name))

    found = []
    for path, callback in commands(cli.app):
        for parameter in inspect.signature(callback).parameters.values():
            if str(parameter.annotation) in {"int", "float", "Optional[int]", "Optional[float]"}:
                found.append((path, parameter.default.param_decls[0]))
    return found


NUMERIC_OPTIONS = _numeric_options()


def test_the_numeric_options_are_found():
    """The signature walk finds the numeric options of the commands (a rename of the walk's inputs shows here)."""
    assert {(("wipe",), "--periods"), (("wipe",), "--amplitude"), (("haptic",), "--push"), (("sweep", "run"), "--workers"),
            (("mtrnn", "evaluate"), "--trials"), (("mtrnn", "evaluate"), "--jitter-mm")} <= set(NUMERIC_OPTIONS)
    assert sum(option == "--seed" for _, option in NUMERIC_OPTIONS) == 6


@pytest.mark.parametrize("path, option", NUMERIC_OPTIONS, ids=[f"{' '.join(p)} {o}" for p, o in NUMERIC_OPTIONS])
@pytest.mark.parametrize("value", ["three", "1.5x", ""])
def test_a_value_that_is_not_a_number_is_refused_with_the_allowed_range(tmp_path, run, path, option, value):
    """A numeric option given text exits 2 with one line naming the option, the value and the range its check enforces."""
    result = run([*path, option, value], tmp_path)
    assert_bad_input(result, f"bootstrap: {option} {value!r}: must be ")
    assert any(c.isdigit() for c in result.stderr.split("must be ", 1)[1]), result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "args, out_of_range",
    [
        (["wipe", "sponge_s", "--periods"], "0"),
        (["wipe", "sponge_s", "--amplitude"], "0"),
        (["wipe", "sponge_s", "--seed"], "-1"),
        (["cycle", "sponge_s", "--run", "r", "--seed"], "-1"),
        (["calibrate-haptic", "sponge_s", "--seed"], "-1"),
        (["haptic", "collect", "--push"], "7"),
        (["sweep", "run", "spec.toml", "--out", "r", "--workers"], "0"),
    ],
)
def test_a_value_that_is_not_a_number_names_the_range_an_out_of_range_one_does(tmp_path, run, args, out_of_range):
    """Text and an out-of-range number for the same option state the same allowed range."""
    (tmp_path / "spec.toml").write_text('[grid]\nseed = [0]\n')
    allowed = [run([*args, value], tmp_path).stderr.strip().split(": must be ", 1)[-1] for value in ("three", out_of_range)]
    assert allowed[0] == allowed[1], allowed
    assert not (tmp_path / "r").exists()


def test_the_numeric_parser_gives_numbers_and_passes_defaults_through():
    """The numeric options' parser turns the text into an int or a float (as int() and float() read it) and leaves a default as it is."""
    sys.path.insert(0, str(ROOT))
    import cli

    periods, amplitude = cli._number("--periods", int, "an integer"), cli._number("--amplitude", float, "a number")
    assert periods("6") == 6 and type(periods("6")) is int and periods(" 7 ") == 7
    assert amplitude("1.5") == 1.5 and type(amplitude("2")) is float and amplitude("1e3") == 1000.0
    assert periods(6) == 6 and amplitude(None) is None
    with pytest.raises(__import__("bootstrap.errors").errors.BadInput, match=r"^--periods '1\.0': must be an integer$"):
        periods("1.0")


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["objects", "--catalog", "mine", "--catalog", "mine"], ["--catalog given 2 times (mine, mine)", "give it once"]),
        (["campaign", "--run", "a", "--catalog", "mine", "--objects", "sponge_s", "--run", "b"], ["--run given 2 times (a, b)"]),
        (["wipe", "sponge_s", "--periods=2", "--periods", "3"], ["--periods given 2 times (2, 3)"]),
        (["mtrnn", "evaluate", "--run", "m", "--untrained", "u", "--untrained", "v"], ["--untrained given 2 times (u, v)"]),
    ],
    ids=["same-catalog-twice", "two-runs", "two-periods", "two-untrained"],
)
def test_an_option_of_one_value_given_again_is_refused(tmp_path, run, args, fragments):
    """A single-valued option given more than once (the last would silently win) exits 2 naming it and its values, before anything is read or written."""
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "sponge_s.toml").write_text(GOOD)
    assert_bad_input(run(args, tmp_path), *fragments)
    assert sorted(path.name for path in tmp_path.iterdir()) == ["mine"]


def test_options_that_repeat_by_design_still_repeat(tmp_path, run):
    """Flags given twice and `mtrnn table`'s repeated --run (runs pooled) are not refused as repeats."""
    result = run(["objects", "--json", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    result = run(["mtrnn", "table", "--run", "a", "--run", "b"], tmp_path)
    assert result.returncode == 2 and "given 2 times" not in result.stderr and "--run a" in result.stderr


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["sweep", "run", "spec.toml", "--out", "--out", "a", "--out", "b"], ["--out given 2 times (--out, b)"]),
        (["sweep", "run", "spec.toml", "--address", "--out", "--out", "a", "--out", "b"], ["--out given 2 times (a, b)"]),
        (["wipe", "sponge_s", "--json", "--seed", "1", "--seed=--seed"], ["--seed given 2 times (1, --seed)"]),
    ],
    ids=["value-like-the-option", "value-of-another-option", "equals-form"],
)
def test_a_repeated_option_names_the_values_it_was_given(tmp_path, run, args, fragments):
    """The values a repeated option is shown with are the ones the parser gave it: a token that is another option's
    value (or this one's) is not counted as an occurrence."""
    assert_bad_input(run(args, tmp_path), *fragments)


def test_help_is_shown_even_with_an_option_given_twice(tmp_path, run):
    """`--help` wins over the other options, as it does over any bad value: a repeated option does not hide it."""
    result = run(["objects", "--catalog", "a", "--catalog", "b", "--help"], tmp_path)
    assert result.returncode == 0, result.stderr
    assert "--catalog" in result.stdout and result.stderr == ""
