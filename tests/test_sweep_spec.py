"""Sweep specs, points and manifests without simulation: validation, names, orders, resume rules, status."""

from __future__ import annotations

import json
import os
import shutil
import tomllib
from pathlib import Path

import pytest

from bootstrap.catalog import DEFAULT_CATALOG_DIR, TABLE_I_ORDER
from bootstrap.cycle.config import ExperimentConfig
from bootstrap.errors import BadInput
from bootstrap.sweep.grid import points
from bootstrap.sweep.manifest import MANIFEST_NAME, open_sweep, read_manifest, spec_differences, sweep_status
from bootstrap.sweep.settings import SWEEP_BASE, config_keys, experiment_for, object_order
from bootstrap.sweep.spec import EXAMPLE_SPEC, load_spec, parse_spec, write_example
from bootstrap.sweep.task import PointTask, check_sweep_visible, run_point


def spec_of(text: str, base: Path = Path("/tmp")):
    return parse_spec(tomllib.loads(text), "s.toml", base)


def test_the_example_spec_is_valid_and_init_writes_it(tmp_path):
    """`sweep init` writes the commented example, which parses to a grid of 2 sensors x 5 seeds; it never overwrites, nor writes through a link."""
    path = write_example(tmp_path / "sweep.toml")
    spec = load_spec(path)
    assert spec.grid == {"sensor": ("camera", "haptic"), "seed": (0, 1, 2, 3, 4)}
    assert spec.fixed["grasp.enabled"] is True and spec.lists["three"] == ("sponge_s", "foam", "metal_can")
    assert path.read_text() == EXAMPLE_SPEC
    with pytest.raises(BadInput, match="exists"):
        write_example(path)
    (tmp_path / "planted.toml").symlink_to(tmp_path / "victim.toml")  # a dangling link is not followed
    with pytest.raises(BadInput, match="exists"):
        write_example(tmp_path / "planted.toml")
    assert not (tmp_path / "victim.toml").exists()


@pytest.mark.parametrize(
    "text, fragments",
    [
        ('[grid]\nsensor = ["sonar"]', ["[grid]", "sensor = 'sonar'", "camera, haptic"]),
        ('[grid]\ncycle.max_period = [3]', ["unknown setting 'cycle.max_period'", "cycle.max_periods"]),
        ('[grid]\nfoo = [1]', ["unknown setting 'foo'", "seed, objects, catalog, surface, sensor"]),
        ('[grid]\ncycle.max_periods = ["a"]', ["cycle.max_periods = 'a'", "expected an integer"]),
        ('[grid]\ncycle.max_periods = [0]', ["cycle.max_periods = 0", ">= 1"]),
        ('[fixed]\nmodels.amplitude.C = -1', ["[fixed]", "models.amplitude.C = -1", "> 0"]),
        ('[grid]\nsurface = ["sand"]', ["surface = sand", "wood, glass"]),
        ('[grid]\nseed = "3..1"', ["seed = '3..1'", "A <= B"]),
        ('[grid]\nseed = [0, -1]', ["seed = -1", ">= 0"]),
        ('[grid]\nsensor = "camera"', ["sensor = 'camera'", "non-empty list"]),
        ('[grid]\nsensor = ["camera", "camera"]', ["names a value twice"]),
        ('[fixed]\nobjects = "shuffle:x"', ["objects = 'shuffle:x'", "paper, reverse, shuffle:K"]),
        ('[fixed]\nobjects = "mine"', ["objects = 'mine'", "[lists]"]),
        ('[grid]\nseed = [1]\n[fixed]\nseed = 2', ["both in [grid] and in [fixed]"]),
        ('[fixed]\ngrasp.enabled = 1', ["grasp.enabled = 1", "true or false"]),
        ('[fixed]\ngrasp.lateral_sd_mm = 1e9', ["grasp.lateral_sd_mm = 1000000000.0", ">= 0 and <= 20"]),
        ('[grid]\ngrasp.tilt_sd_deg = [1.0, 45.0]', ["[grid]: grasp.tilt_sd_deg = 45.0", "<= 10"]),
        ('[runs]\nx = 1', ["unknown table or key 'runs'", "[grid], [fixed], [lists]"]),
        ('', ["s.toml: no settings", "[grid]", "[fixed]", "sweep init"]),
        ('[grid]\n[fixed]\n[lists]\nthree = ["foam"]', ["s.toml: no settings"]),
        ('[lists]\nmine = []', ["[lists].mine", "non-empty list"]),
        ('[fixed]\nobjects = "paper"\n[lists]\npaper = ["sponge_s"]', ["[lists].paper", "built-in order", "another name"]),
        ('[lists]\n"shuffle:3" = ["sponge_s"]', ["[lists].shuffle:3", "built-in order"]),
        ('[fixed]\nwipe.force_target_n = nan', ["[fixed]: wipe.force_target_n = nan", "finite number > 0 and <= 100"]),
        ('[fixed]\nwipe.force_target_n = 1e9', ["wipe.force_target_n = 1000000000.0", "<= 100"]),
        ('[grid]\nwipe.force_target_n = [25.0, -5.0]', ["[grid]: wipe.force_target_n = -5.0", "> 0"]),
        ('[fixed]\nwipe.b_minus = 7', ["wipe.b_minus = 7", "> 0 and < 1"]),
        ('[fixed]\nworld.camera.width_px = 0', ["world.camera.width_px = 0", ">= 1 and <= 2048"]),
        ('[fixed]\nworld.camera.fov_deg = 500', ["world.camera.fov_deg = 500", "> 0 and <= 120"]),
        ('[fixed]\nworld.camera.far_m = 0.01', ["world.camera.far_m = 0.01", "> 0.1"]),
        ('[fixed]\nworld.camera.target_m = [-0.186, 0.12, 1.493]', ["target_m", "must differ from eye_m"]),
        ('[fixed]\nhaptic.particles = 100000000', ["haptic.particles = 100000000", "<= 1000000"]),
        ('[fixed]\ncamera.frames_per_period = 1000000', ["camera.frames_per_period = 1000000", "<= 120"]),
        ('[fixed]\nworld.physics_hz = 100000000', ["world.physics_hz = 100000000", "<= 2400"]),
        ('[fixed]\nstop.min_periods = 1000', ["stop.min_periods = 1000", "<= 50"]),
        ('[fixed]\nwipe.adaptation_periods = 0', ["wipe.adaptation_periods = 0", "integer >= 1 and <= 50"]),
        ('[fixed]\nwipe.adaptation_max_reproductions = -1', ["wipe.adaptation_max_reproductions = -1", "integer >= 1"]),
        ('[fixed]\nwipe.force_band_n = inf', ["wipe.force_band_n = inf", "finite number > 0"]),
        ('[fixed]\nwipe.clearance_m = -1', ["wipe.clearance_m = -1", "> 0"]),
        ('[fixed]\ncamera.frame_px = [0, 0]', ["camera.frame_px = [0, 0]", "integer >= 1"]),
        ('[fixed]\ncycle.max_periods = 100000', ["cycle.max_periods = 100000", "<= 50"]),
        ('[fixed]\nworld.table_top_z_m = -inf', ["world.table_top_z_m = -inf", "finite number"]),
        ('[fixed]\nworld.control_hz = 480', ["world.control_hz = 480", "<= 240"]),
        ('[fixed]\nobjects = "one"\n[lists]\none = ["sponge_s", "nope"]', ["[lists].one: unknown object 'nope'", "valid: cardboard_box"]),
        ('[grid]\nseed = [0]\n[lists]\nspare = ["sponge_s", "fom"]', ["[lists].spare: unknown object 'fom'", "did you mean foam"]),
        ('[fixed]\ncatalog = "/nonexistent_catalog"', ["[fixed]: catalog = /nonexistent_catalog: no such directory"]),
    ],
)
def test_a_bad_spec_is_refused_in_one_line(text, fragments):
    """Every bad key or value is one BadInput line naming the file, the key, the value and what is allowed."""
    with pytest.raises(BadInput) as error:
        spec_of(text)
    message = str(error.value)
    assert "\n" not in message and message.startswith("s.toml")
    for fragment in fragments:
        assert fragment in message, message


def test_a_file_that_is_not_toml_names_itself(tmp_path):
    """A spec that does not parse is refused naming the file."""
    path = tmp_path / "bad.toml"
    path.write_text("[grid\n")
    with pytest.raises(BadInput, match=f"{path}: not valid TOML"):
        load_spec(path)


def test_every_config_field_is_a_key_and_maps_onto_the_config():
    """Grid keys map onto ExperimentConfig by dotted name: each key's value lands in that field."""
    assert {"sensor", "world.surface", "cycle.max_periods", "models.amplitude.C", "grasp.enabled"} <= set(config_keys())
    config = experiment_for({"sensor": "haptic", "surface": "glass", "cycle.max_periods": 5, "models.amplitude.gamma": 0.25})
    assert (config.sensor, config.surface, config.cycle.max_periods, config.models.amplitude.gamma) == ("haptic", "glass", 5, 0.25)
    assert config.grasp.enabled and config.models.amplitude.C == ExperimentConfig().models.amplitude.C
    assert experiment_for({}) == SWEEP_BASE and SWEEP_BASE.grasp.enabled and not ExperimentConfig().grasp.enabled


def test_orders_are_permutations_and_shuffles_are_seeded():
    """paper, reverse and shuffle:K order Table I's 12; the same K gives the same order, another K another."""
    assert object_order("paper", {}) == TABLE_I_ORDER
    assert object_order("reverse", {}) == TABLE_I_ORDER[::-1]
    shuffled = [object_order(f"shuffle:{k}", {}) for k in (1, 1, 2)]
    assert sorted(shuffled[0]) == sorted(TABLE_I_ORDER)
    assert shuffled[0] == shuffled[1] != shuffled[2]
    assert object_order("mine", {"mine": ("foam", "sponge_s")}) == ("foam", "sponge_s")


def test_points_are_named_by_their_settings_and_more_seeds_keep_the_names(tmp_path):
    """Every combination is a point named key-value (seed last); adding seeds adds names and keeps the old ones."""
    small = points(spec_of('[grid]\nseed = "0..1"\nsensor = ["camera", "haptic"]'))
    assert [p.name for p in small] == [
        "sensor-camera__seed-0", "sensor-camera__seed-1", "sensor-haptic__seed-0", "sensor-haptic__seed-1",
    ]
    more = points(spec_of('[grid]\nseed = "0..2"\nsensor = ["camera", "haptic"]'))
    assert {p.name for p in small} < {p.name for p in more} and len(more) == 6
    assert small[0].settings["objects"] == "paper" and small[0].objects == TABLE_I_ORDER
    for folder in ("a", "b"):
        shutil.copytree(DEFAULT_CATALOG_DIR, tmp_path / folder / "objects")
    with pytest.raises(BadInput, match="same run name"):
        points(spec_of('[grid]\ncatalog = ["a/objects", "b/objects"]', tmp_path))


def test_only_added_seeds_are_accepted_on_the_same_folder(tmp_path):
    """The same spec, or more seeds, reopens a sweep's folder; any other change is refused naming it."""
    spec = spec_of('[grid]\nseed = [0, 1]\nsensor = ["camera"]')
    first = open_sweep(tmp_path / "s", spec, points(spec))
    more = spec_of('[grid]\nseed = [0, 1, 2]\nsensor = ["camera"]')
    again = open_sweep(tmp_path / "s", more, points(more))
    assert again.sweep_id == first.sweep_id and len(again.points) == 3
    for text, fragment in (
        ('[grid]\nseed = [0, 1, 2]\nsensor = ["haptic"]', '[grid] sensor = ["haptic"] (the sweep has ["camera"])'),
        ('[grid]\nseed = [0]\nsensor = ["camera"]', "[grid] seed drops [1, 2]"),
        ('[grid]\nseed = [0, 1, 2]\nsensor = ["camera"]\n[fixed]\ncycle.max_periods = 4', "[fixed] cycle.max_periods = 4 (the sweep has absent)"),
    ):
        changed = spec_of(text)
        with pytest.raises(BadInput, match="differs from the sweep") as error:
            open_sweep(tmp_path / "s", changed, points(changed))
        assert fragment in str(error.value)
    assert spec_differences(first.spec, first.spec) == []


def test_a_sweep_killed_as_it_wrote_its_first_manifest_starts_again_in_its_folder(tmp_path):
    """The temporary a kill leaves beside a manifest not yet renamed into place does not make the folder foreign; other hidden files still do."""
    from bootstrap.files import temporary_name

    spec = spec_of('[grid]\nseed = [0]')
    (tmp_path / "killed").mkdir()
    (tmp_path / "killed" / temporary_name(MANIFEST_NAME)).write_text('{"half": ')
    open_sweep(tmp_path / "killed", spec, points(spec))
    assert read_manifest(tmp_path / "killed").points[0]["run"] == "runs/seed-0"
    for planted in (".sweep.json.tmp", ".sweep.json.0123456789abcdef.tmp.x", ".log.sqlite.0123456789abcdef.tmp"):
        folder = tmp_path / planted.replace(".", "_")
        folder.mkdir()
        (folder / planted).write_text("")
        with pytest.raises(BadInput, match="not empty"):
            open_sweep(folder, spec, points(spec))


def test_a_new_folder_must_be_empty_and_the_manifest_is_json(tmp_path):
    """A sweep starts only in a new or empty folder; its manifest records the spec and each point's run folder."""
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    spec = spec_of('[grid]\nseed = [0]')
    with pytest.raises(BadInput, match="not empty"):
        open_sweep(tmp_path / "busy", spec, points(spec))
    open_sweep(tmp_path / "new", spec, points(spec))
    data = json.loads((tmp_path / "new" / MANIFEST_NAME).read_text())
    assert data["points"][0]["run"] == "runs/seed-0" and data["spec"]["grid"] == {"seed": [0]}
    assert read_manifest(tmp_path / "new").failures == {}


def test_status_is_pending_before_anything_ran_and_failed_with_its_reason(tmp_path):
    """With no run folder a point is pending; a recorded failure shows with its one-line reason."""
    spec = spec_of('[grid]\nseed = [0, 1]')
    manifest = open_sweep(tmp_path, spec, points(spec))
    assert [p.status for p in sweep_status(tmp_path).points] == ["pending", "pending"]
    manifest.failures["seed-1"] = {"reason": "unknown object 'x'", "host": "h", "at": 0.0}
    from bootstrap.sweep.manifest import write_manifest

    write_manifest(tmp_path, manifest)
    status = sweep_status(tmp_path)
    assert [(p.status, p.reason) for p in status.points] == [("pending", None), ("failed", "unknown object 'x'")]
    assert status.counts == {"done": 0, "failed": 1, "running": 0, "pending": 1}


def test_a_worker_that_cannot_see_the_folder_fails_its_point_clearly(tmp_path):
    """A worker without the sweep's folder (no shared storage) returns a failure naming the folder and the fix."""
    with pytest.raises(BadInput, match="cannot see the sweep folder"):
        check_sweep_visible(tmp_path / "elsewhere", "abc")
    task = PointTask(str(tmp_path / "elsewhere"), "abc", "seed-0", str(tmp_path / "elsewhere/runs/seed-0"),
                     str(tmp_path), ("sponge_s",), 0, SWEEP_BASE)
    outcome = run_point(task)
    assert outcome.status == "failed" and "every node mounts at the same path" in outcome.reason
    assert not (tmp_path / "elsewhere").exists()
    assert "WIPE_BOOTSTRAP_RENDER_SERVER" not in os.environ  # the point's own setting ends with it


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["sweep", "run", "bad.toml", "--out", "out"], "bad.toml [grid]: sensor = 'sonar'"),
        (["sweep", "run", "none.toml", "--out", "out"], "none.toml: no such spec file"),
        (["sweep", "run", "good.toml", "--out", "out", "--engine", "slurm"], "--engine slurm: must be one of local, ray"),
        (["sweep", "run", "good.toml", "--out", "out", "--address", "h:6379"], "--address h:6379: only with --engine ray"),
        (["sweep", "run", "good.toml", "--out", "out", "--workers", "0"], "--workers 0: must be an integer >= 1"),
        (["sweep", "status", "out"], "out: not a sweep folder (no sweep.json; start one with `bootstrap sweep run SPEC --out out`)"),
        (["sweep", "status", "good.toml"], "good.toml: not a sweep folder (no sweep.json)"),
        (["sweep", "run", ".", "--out", "out"], ".: a folder, not a spec file"),
        (["sweep", "table", "out", "--format", "html"], "--format html: must be one of"),
        (["sweep", "init", "good.toml"], "good.toml: exists"),
    ],
)
def test_sweep_commands_refuse_bad_input_with_exit_2(tmp_path, run, args, fragment):
    """Bad specs and options exit 2 with one line naming them, and no sweep folder is made."""
    (tmp_path / "bad.toml").write_text('[grid]\nsensor = ["sonar"]\n')
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    result = run(args, tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr
    assert not (tmp_path / "out").exists()


def test_ray_not_installed_is_refused_before_the_sweep_folder_is_made(tmp_path, run, monkeypatch):
    """`--engine ray` where Ray cannot be imported: exit 2, one line naming the extra, no progress bar, no folder."""
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *args: None if name == "ray" else find_spec(name, *args))
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    result = run(["sweep", "run", "good.toml", "--out", "out", "--engine", "ray"], tmp_path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip().splitlines() == ["bootstrap: --engine ray: Ray is not installed; install the extra: pip install -e '.[cluster]'"]
    assert not (tmp_path / "out").exists()


def test_sweep_init_writes_the_example(tmp_path, run):
    """`sweep init FILE` writes the example spec and prints its path."""
    result = run(["sweep", "init", "new.toml"], tmp_path)
    assert result.returncode == 0 and result.stdout.strip() == "new.toml"
    assert load_spec(tmp_path / "new.toml").grid["sensor"] == ("camera", "haptic")


def test_features_is_a_grid_key_and_brings_its_model_settings():
    """`features = ["paper", "press"]` is a grid key; press takes its own SVR settings, which models.* keys override."""
    spec = spec_of('[grid]\nfeatures = ["paper", "press"]')
    assert [p.name for p in points(spec)] == ["features-paper", "features-press"]
    press = experiment_for({"features": "press"})
    assert press.features == "press" and press.models == SWEEP_BASE.with_features("press").models
    assert experiment_for({"features": "press", "models.amplitude.C": 7.0}).models.amplitude.C == 7.0
    with pytest.raises(BadInput, match="features = 'touch'"):
        spec_of('[grid]\nfeatures = ["touch"]')


@pytest.mark.parametrize("out", ["afile", "busy", "old"])
def test_a_refused_sweep_run_prints_one_line_and_changes_nothing(tmp_path, run, out):
    """`sweep run` into a file, a non-empty folder that is no sweep, or a sweep of another spec: exit 2, one line (no progress bar), nothing written."""
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    (tmp_path / "afile").write_text("")
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    other = spec_of('[grid]\nseed = [0]\nsensor = ["haptic"]')
    open_sweep(tmp_path / "old", other, points(other))
    manifest = (tmp_path / "old" / MANIFEST_NAME).read_bytes()
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    result = run(["sweep", "run", "good.toml", "--out", out], tmp_path)
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and f"{tmp_path / out}" in result.stderr, result.stderr
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
    assert (tmp_path / "old" / MANIFEST_NAME).read_bytes() == manifest


def _small_sweep(tmp_path: Path) -> Path:
    """A sweep folder of a 2 x 2 grid (sensor x features) with no point run yet."""
    spec = spec_of('[grid]\nseed = [0]\nsensor = ["camera", "haptic"]\nfeatures = ["paper", "press"]')
    open_sweep(tmp_path / "sw", spec, points(spec))
    return tmp_path / "sw"


@pytest.mark.parametrize(
    "by, fragment",
    [
        ("", "--by '': give a comma-separated list"),
        (",", "--by ',': give a comma-separated list"),
        (" , ", "--by ' , ': give a comma-separated list"),
        ("sensor,", "--by 'sensor,': give a comma-separated list of the sweep's settings, with no empty item"),
        ("sensor,,features", "with no empty item"),
        ("features,features", "--by features,features: names 'features' twice"),
        ("sensor,colour", "'colour' is not a setting of this sweep"),
    ],
)
@pytest.mark.parametrize("command", ["table", "plot"])
def test_sweep_by_that_names_no_setting_or_one_twice_is_refused(tmp_path, run, command, by, fragment):
    """`--by` naming no setting, a setting twice, or an unknown one: exit 2 with one line, as an empty --objects is."""
    _small_sweep(tmp_path)
    result = run(["sweep", command, "sw", "--by", by], tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr


DAMAGES = {
    "points a string": lambda m: m.update(points="runs"),
    "a point without run": lambda m: m["points"][0].pop("run"),
    "spec a number": lambda m: m.update(spec=7),
    "spec without grid": lambda m: m["spec"].pop("grid"),
    "settings null": lambda m: m["points"][0].update(settings=None),
    "objects a number": lambda m: m["points"][0].update(objects=7),
    "run outside the folder": lambda m: m["points"][0].update(run="../elsewhere"),
    "failure without reason": lambda m: m.update(failures={"seed-0": {"host": "h", "at": 0.0}}),
    "sweep_id a list": lambda m: m.update(sweep_id=[]),
    "a point given twice": lambda m: m["points"].append(dict(m["points"][0])),
    "two points in one run folder": lambda m: m["points"].append(dict(m["points"][0], name="other")),
    "settings without a seed": lambda m: m["points"][0]["settings"].pop("seed"),
    "a seed of text": lambda m: m["points"][0]["settings"].update(seed="0"),
}


@pytest.mark.parametrize("damage", DAMAGES)
@pytest.mark.parametrize("command", [["status"], ["table"], ["plot"], ["table", "--by", "sensor"], ["run", "good.toml", "--out"]])
def test_a_damaged_manifest_is_refused_by_every_sweep_command(tmp_path, run, command, damage):
    """A sweep.json of the right kind but with wrong types or missing keys: exit 2, one line `sweep.json: damaged manifest (...)`, the file untouched."""
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    spec = load_spec(tmp_path / "good.toml")
    open_sweep(tmp_path / "sw", spec, points(spec))
    path = tmp_path / "sw" / MANIFEST_NAME
    data = json.loads(path.read_text())
    DAMAGES[damage](data)
    path.write_text(json.dumps(data))
    damaged = path.read_bytes()
    result = run(["sweep", *command, "sw"], tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{MANIFEST_NAME}: damaged manifest (" in lines[0], result.stderr
    assert path.read_bytes() == damaged and sorted(p.name for p in (tmp_path / "sw").iterdir()) == [MANIFEST_NAME]


def test_a_catalog_is_read_when_the_spec_is(tmp_path):
    """A spec's catalogs must exist and hold the reference and every point's objects: checked at load, naming the catalog of a grid."""
    (tmp_path / "empty").mkdir()
    (tmp_path / "half").mkdir()
    shutil.copy(DEFAULT_CATALOG_DIR / "sponge_s.toml", tmp_path / "half")
    (tmp_path / "nosponge").mkdir()
    shutil.copy(DEFAULT_CATALOG_DIR / "foam.toml", tmp_path / "nosponge")
    for text, fragment in (
        ('[fixed]\ncatalog = "empty"', "[fixed]: catalog = %s: the directory holds no *.toml object files" % (tmp_path / "empty")),
        ('[fixed]\ncatalog = "nosponge"', "[fixed]: catalog = %s lacks the reference object sponge_s" % (tmp_path / "nosponge")),
        ('[fixed]\ncatalog = "half"', "s.toml: objects = 'paper': unknown object 'sponge_m'"),
        ('[grid]\ncatalog = ["%s", "half"]\n[fixed]\nobjects = "two"\n[lists]\ntwo = ["sponge_s", "foam"]' % DEFAULT_CATALOG_DIR,
         "s.toml [lists].two (catalog %s): unknown object 'foam'" % (tmp_path / "half")),
    ):
        with pytest.raises(BadInput) as error:
            spec_of(text, tmp_path)
        assert fragment in str(error.value) and "\n" not in str(error.value), str(error.value)
    assert spec_of('[fixed]\ncatalog = "half"\nobjects = "one"\n[lists]\none = ["sponge_s"]', tmp_path).fixed["catalog"] == str(tmp_path / "half")


@pytest.mark.parametrize(
    "text, fragment",
    [
        ('[fixed]\nwipe.force_target_n = nan\n', "bad.toml [fixed]: wipe.force_target_n = nan: must be a finite number"),
        ('[fixed]\ncatalog = "nonexist_cat"\n', "bad.toml [fixed]: catalog = nonexist_cat: no such directory"),
        ('[fixed]\nobjects = "one"\n[lists]\none = ["sponge_s", "nope"]\n', "bad.toml [lists].one: unknown object 'nope'"),
        ('[grid]\nseed = "0..100000"\n', "bad.toml [grid]: seed = '0..100000': 100,001 seeds; a sweep has at most 10,000 points"),
        ('[grid]\nseed = "0..999999999999999999"\n', "a sweep has at most 10,000 points"),
        ('[fixed]\nwipe.force_target_n = 1' + '0' * 400 + '\n', "wipe.force_target_n = 1000"),
        ('[fixed]\nwipe.force_target_n = 1979-05-27\n', "wipe.force_target_n = 1979-05-27: expected a number, got 1979-05-27"),
        ('[grid]\nseed = "0..1' + '0' * 5000 + '"\n', "a bound of more than 100 digits"),
        ('[fixed]\nobjects = "shuffle:1' + '0' * 5000 + '"\n', "must be paper, reverse, shuffle:K"),
        ('[grid]\nseed = [1' + '0' * 400 + ']\n', "would name a run folder of 406 bytes"),
        ('[grid]\nseed = "0..2999"\nsensor = ["camera", "haptic"]\nfeatures = ["paper", "press"]\n',
         "bad.toml [grid]: 3000 seed x 2 sensor x 2 features make 12,000 points; a sweep has at most 10,000"),
    ],
)
def test_a_spec_value_refused_at_load_writes_nothing(tmp_path, run, text, fragment):
    """`sweep run` with a bad value, catalog or object id: exit 2 with one line, and no sweep folder, manifest or run folder."""
    (tmp_path / "bad.toml").write_text(text)
    result = run(["sweep", "run", "bad.toml", "--out", "out"], tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and len(lines[0]) < 400, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_the_period_bound_is_the_same_for_wipe_and_a_sweep(tmp_path, run):
    """`wipe --periods` and a spec's cycle.max_periods take the one bound MAX_PERIODS: it is allowed, one more is refused."""
    from bootstrap.skills.limits import MAX_PERIODS

    assert spec_of(f"[fixed]\ncycle.max_periods = {MAX_PERIODS}").fixed["cycle.max_periods"] == MAX_PERIODS
    with pytest.raises(BadInput, match=f"cycle.max_periods = {MAX_PERIODS + 1}: must be an integer >= 1 and <= {MAX_PERIODS}"):
        spec_of(f"[fixed]\ncycle.max_periods = {MAX_PERIODS + 1}")
    result = run(["wipe", "sponge_s", "--periods", str(MAX_PERIODS + 1)], tmp_path)
    assert result.returncode == 2 and f"<= {MAX_PERIODS}" in result.stderr, result.stderr


def test_a_worker_orphaned_mid_task_leaves_once_its_task_has_unwound():
    """The driver SIGKILLed while a worker runs a point: the watchdog interrupts the task and, once it has unwound, ends the worker (it used to wait for a next task forever)."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent(
        """
        import os, threading, time
        from bootstrap.sweep import local
        local._worker.update(busy=True)
        local._start_worker(threading.Event(), os.getppid() + 1_000_000)  # a parent that is not ours: orphaned at once
        try:
            for _ in range(300):
                time.sleep(0.1)  # the task: a campaign, which returns to Python between its simulation steps
        except KeyboardInterrupt:
            local._worker["busy"] = False  # its run log rolled back and released
            print("interrupted", flush=True)
        time.sleep(30)  # the pool's worker loop, waiting for a next task that never comes
        print("still here")
        """
    )
    root = Path(__file__).resolve().parent.parent
    child = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=20,
        env={**__import__("os").environ, "PYTHONPATH": str(root)},
    )
    assert child.stdout.split() == ["interrupted"] and child.returncode == 0, (child.stdout, child.stderr)


def test_sweep_table_of_a_sweep_with_points_not_done_says_which_in_one_line(tmp_path, run):
    """`sweep table` aggregates only finished objects: with a failed and a pending point, one line on stderr names both and their progress."""
    from bootstrap.sweep.manifest import write_manifest

    spec = spec_of('[grid]\nseed = [0, 1]')
    manifest = open_sweep(tmp_path / "sw", spec, points(spec))
    manifest.failures["seed-1"] = {"reason": "probe of x: too soft", "host": "h", "at": 0.0}
    write_manifest(tmp_path / "sw", manifest)
    result = run(["sweep", "table", str(tmp_path / "sw"), "--format", "json"], tmp_path)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {"objects": [], "conditions": []}
    assert result.stderr == (
        f"bootstrap: sweep {tmp_path / 'sw'}: 2 of 2 points not done, only their finished objects are in: "
        f"seed-0 pending (0/12 objects), seed-1 failed (0/12 objects); see `bootstrap sweep status {tmp_path / 'sw'}`\n"
    )
    assert sweep_status(tmp_path / "sw").incomplete_note(shown=1).endswith("seed-0 pending (0/12 objects) and 1 more; see `bootstrap sweep status " + str(tmp_path / "sw") + "`")


@pytest.mark.parametrize("out", ["out", "nested/out/"])
def test_sweep_run_and_sweep_status_name_the_folder_alike(tmp_path, run, monkeypatch, out):
    """`sweep run --json` names the sweep's folder as `sweep status --json` does: as the user gave it, not made absolute."""
    monkeypatch.setattr("bootstrap.sweep.local.run_local", lambda tasks, *args: None)  # the points stay pending
    (tmp_path / "spec.toml").write_text('[grid]\nseed = [0]\n')
    ran = run(["sweep", "run", "spec.toml", "--out", out, "--json"], tmp_path)
    assert ran.returncode == 0, ran.stderr
    status = run(["sweep", "status", out, "--json"], tmp_path)
    assert status.returncode == 0, status.stderr
    assert json.loads(ran.stdout) == json.loads(status.stdout)
    assert json.loads(ran.stdout)["sweep"] == str(Path(out))


def test_the_api_names_the_sweep_folder_alike_for_run_and_status(tmp_path, monkeypatch):
    """`bootstrap.run_sweep` and `bootstrap.sweep_status` given the same text name the folder alike (as a path prints it)."""
    from bootstrap import api

    monkeypatch.setattr("bootstrap.sweep.local.run_local", lambda tasks, *args: None)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "spec.toml").write_text('[grid]\nseed = [0]\n')
    assert api.run_sweep("spec.toml", "out/").sweep_dir == api.sweep_status("out/").sweep_dir == "out"
