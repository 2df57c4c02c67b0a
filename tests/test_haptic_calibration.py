"""The haptic calibration as library code (issue 11): the fit, merging, the user's file; no PyBullet."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bootstrap.errors import BadInput
from bootstrap.geometry import Footprint
from bootstrap.haptic import ContactModel, HapticRecord, ParticleSet, Task, estimate_effect
from bootstrap.haptic.calibration import (
    AbsorbCalibration,
    AbsorbFit,
    CalibrationTrial,
    MissingCalibration,
    absorb_calibration,
    combine_calibrations,
    fit_absorb_model,
    for_catalog,
    load_calibration_file,
)

CENTRE, RADII = (0.3, 0.0), (0.08, 0.07)
FACE = Footprint("box", (0.0, 0.0), 0.0, half_x_m=0.045, half_y_m=0.03)
MU_GRID = (-2.5, -2.0, -1.5, -1.0)
SEED, PARTICLES = 7, 2000


def _record(periods: int, force_n: float) -> HapticRecord:
    """A figure-eight of ``periods`` 2 s periods at 60 Hz over the ellipse, pressing ``force_n`` on a table at z = 0.8."""
    t = np.arange(int(periods * 120)) / 60.0
    xy = np.column_stack([CENTRE[0] + 0.06 * np.sin(np.pi * t), CENTRE[1] + 0.05 * np.sin(2 * np.pi * t)])
    force = np.zeros((len(t), 3))
    force[:, 2] = -(force_n + 3.0 * np.sin(7.0 * t))
    return HapticRecord(t, np.column_stack([xy, np.full(len(t), 0.8)]), force)


def _remaining(record: HapticRecord, model: ContactModel) -> float:
    """Oracle: the haptic sensor's per-grain estimate, as the calibration must reproduce it."""
    rng = np.random.default_rng(SEED)
    particles = ParticleSet.uniform_ellipse(rng, PARTICLES, CENTRE, RADII)
    return estimate_effect(record, particles, FACE, Task.ABSORB, model, rng, per_grain=True).remaining_fraction


def _trials(truth: ContactModel) -> list[CalibrationTrial]:
    """Three trials whose 'camera' saw exactly what ``truth`` estimates."""
    trials = []
    for periods, force in ((1, 40.0), (2, 30.0), (3, 24.0)):
        record = _record(periods, force)
        trials.append(CalibrationTrial(periods, record, 0.7, 0.7 * _remaining(record, truth), CENTRE, RADII))
    return trials


def test_fit_recovers_the_model_that_made_the_observations():
    """Observations made by mu = -1.5, f_max = 37.5 N are fit back exactly (rms 0) on a grid that holds them."""
    truth = ContactModel(mu=-1.5, sigma=0.8, f_max_n=37.5, f_norm_n=25.0)
    fit = fit_absorb_model(_trials(truth), {None: FACE}, SEED, PARTICLES, 25.0, mu_grid=MU_GRID)
    assert (fit.model.mu, fit.model.f_max_n, fit.indentation_share) == (-1.5, 37.5, None)
    assert fit.rms_remaining == pytest.approx(0.0, abs=1e-12)


def test_fit_equals_a_brute_force_search_with_the_estimator():
    """The fast search (labels once per f_max) picks what estimate_effect over every candidate picks, with the same rms."""
    trials = _trials(ContactModel(mu=-1.8, sigma=0.8, f_max_n=30.0, f_norm_n=25.0))
    fit = fit_absorb_model(trials, {None: FACE}, SEED, PARTICLES, 25.0, mu_grid=MU_GRID)
    best = None
    for factor in (1.0, 1.5, 2.0, 3.0):
        for mu in MU_GRID:
            model = ContactModel(mu=mu, sigma=0.8, f_max_n=25.0 * factor, f_norm_n=25.0)
            errors = [_remaining(t.record, model) - t.observed_remaining for t in trials]
            rms = float(np.sqrt(np.mean(np.square(errors))))
            if best is None or rms < best[0]:
                best = (rms, mu, 25.0 * factor)
    assert (fit.rms_remaining, fit.model.mu, fit.model.f_max_n) == pytest.approx(best, abs=1e-12)


def _one_tool(tool: str, mu: float, fill: float, share: float | None = None) -> AbsorbCalibration:
    """A one-tool calibration as calibrate-haptic makes it (camera start ``fill``)."""
    fit_model = ContactModel(mu=mu, sigma=0.8, f_max_n=25.0, f_norm_n=25.0)
    trial = CalibrationTrial(1, _record(1, 25.0), fill, fill / 2, CENTRE, RADII)
    return combine_calibrations([(tool, AbsorbFit(fit_model, share, 0.01), [trial])], {"script": "test", "seed": 1})


def test_merged_adds_tools_and_keeps_the_heaps_share():
    """Merging adds (or replaces) tools with their provenance; patch_fill and the other tools stay the base's."""
    base = absorb_calibration()
    merged = base.merged(_one_tool("new_ball", -1.0, 0.5, share=0.2))
    assert merged.covers("new_ball") and merged.model_for("new_ball").mu == -1.0
    assert merged.sphere_indentation_share["new_ball"] == 0.2
    assert merged.patch_fill == base.patch_fill
    assert all(merged.models[tool] == model for tool, model in base.models.items())
    assert merged.provenance["tools_from"]["new_ball"]["script"] == "test"
    assert merged.digest != base.digest
    replaced = base.merged(_one_tool("sponge_s", -3.0, 0.5))
    assert replaced.model_for("sponge_s").mu == -3.0


def test_a_missing_tool_names_itself():
    """model_for a tool the calibration lacks raises MissingCalibration naming it."""
    with pytest.raises(MissingCalibration, match="'glass_jar'") as error:
        absorb_calibration().model_for("glass_jar")
    assert error.value.tool == "glass_jar"


def test_a_calibration_file_round_trips(tmp_path):
    """What calibrate-haptic --out writes is read back equal (the digest too)."""
    calibration = _one_tool("new_pad", -1.2, 0.7)
    path = tmp_path / "cal.json"
    path.write_text(json.dumps(calibration.to_dict(), indent=1, sort_keys=True))
    again = load_calibration_file(path)
    assert again == calibration and again.digest == calibration.digest


def test_a_calibration_file_saved_with_a_byte_order_mark_reads_the_same(tmp_path):
    """A calibration file re-saved by an editor that writes a UTF-8 BOM reads as the file without it."""
    calibration = _one_tool("new_pad", -1.2, 0.7)
    path = tmp_path / "cal.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(calibration.to_dict()).encode())
    assert load_calibration_file(path) == calibration


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("{not json", "not a JSON calibration file"),
        ("[1, 2]", "expected a JSON object"),
        ("{}", "no surface: must be 'wood'"),
        ('{"surface": "glass", "medium": "pink_sand", "task": "absorb", "models": {}}', "surface = 'glass'"),
        ('{"surface": "wood", "medium": "pink_sand", "task": "absorb", "models": {}}', "at least one tool"),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7,'
            ' "models": {"x": {"mu": 1, "sigma": -1, "f_max_n": 25, "f_norm_n": 25}}}',
            "sigma",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 7,'
            ' "models": {"x": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "patch_fill = 7",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7, "sphere_indentation_share": {"x": "y"},'
            ' "models": {"x": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "sphere_indentation_share.x = 'y': must be a number",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": "0.7",'
            ' "models": {"x": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "patch_fill = '0.7': must be a number",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb",'
            ' "models": {"x": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "missing key patch_fill",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7,'
            ' "models": {"x": {"mu": "m", "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "models.x: contact model: mu = 'm': must be a finite number",
        ),
        ('{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7, "models": {"x": 5}}', "models.x = 5: must be an object"),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7, "provenance": "me",'
            ' "models": {"x": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "provenance = 'me': must be an object",
        ),
        ("[" * 100000 + "]" * 100000, "nested too deeply"),
        ('{"patch_fill": 1' + "0" * 5000 + "}", "a number of thousands of digits"),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7,'
            ' "models": {"x": {"mu": 1e308, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "models.x: contact model: mu = 1e+308: must be within [-100, 100]",
        ),
        (
            '{"surface": "wood", "medium": "pink_sand", "task": "absorb", "patch_fill": 0.7,'
            ' "models": {"Bad tool\\n": {"mu": 1, "sigma": 1, "f_max_n": 25, "f_norm_n": 25}}}',
            "models names tool 'Bad tool\\n': must be a catalog id",
        ),
    ],
)
def test_a_bad_calibration_file_is_one_line_of_bad_input(tmp_path, content, fragment):
    """A damaged or foreign file is BadInput of one line naming the option, the file and the problem."""
    path = tmp_path / "cal.json"
    path.write_text(content)
    with pytest.raises(BadInput) as error:
        load_calibration_file(path)
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"--haptic-calibration {path}") and fragment in message


def _catalog_with(tmp_path, edit=None):
    """The shipped catalog copied to tmp_path, ``edit(text)`` applied to foam.toml."""
    import shutil

    from bootstrap.catalog import DEFAULT_CATALOG_DIR, load_catalog

    folder = tmp_path / "catalog"
    shutil.copytree(DEFAULT_CATALOG_DIR, folder, ignore=shutil.ignore_patterns("targets"))
    if edit is not None:
        (folder / "foam.toml").write_text(edit((folder / "foam.toml").read_text()))
    return load_catalog(folder)


def test_a_catalog_that_keeps_the_shipped_objects_keeps_the_calibration_itself(tmp_path):
    """The shipped objects, copied (even renamed in display): the calibration given is returned as it is."""
    catalog = _catalog_with(tmp_path, lambda text: text.replace('name = "foam"', 'name = "my foam"'))
    assert for_catalog(None, catalog) is None
    shipped = absorb_calibration()
    assert for_catalog(shipped, catalog) is shipped


def test_an_edited_shipped_object_loses_the_shipped_model(tmp_path):
    """foam.toml with another modulus is another tool: no shipped model (it is calibrated as new); the others keep theirs."""
    import re

    catalog = _catalog_with(tmp_path, lambda text: re.sub(r"(?m)^youngs_modulus_pa = .*$", "youngs_modulus_pa = 1e9", text))
    calibration = for_catalog(None, catalog)
    assert not calibration.covers("foam")
    assert calibration.covers("sponge_s") and calibration.covers("styrofoam_ball")
    assert calibration.sphere_indentation_share == absorb_calibration().sphere_indentation_share
    assert calibration.provenance["redefined_by_catalog"] == ["foam"]


def test_a_model_from_the_users_file_is_kept_for_an_edited_object(tmp_path):
    """A --haptic-calibration file's model of foam is the user's own: an edited foam keeps it."""
    import re

    catalog = _catalog_with(tmp_path, lambda text: re.sub(r"(?m)^friction = .*$", "friction = 1.5", text))
    mine = AbsorbCalibration({"foam": ContactModel(mu=0.5, sigma=0.8, f_max_n=25.0, f_norm_n=25.0)}, 0.7, {"script": "me"})
    calibration = absorb_calibration().merged(mine)
    assert for_catalog(calibration, catalog) is calibration


def _file_for(tmp_path, tool: str, material: dict | None):
    """A one-tool calibration file as calibrate-haptic writes it, with ``material`` as its record (None: a file from before the record)."""
    provenance = {"script": "bootstrap calibrate-haptic"} if material is None else {"script": "bootstrap calibrate-haptic", "materials": {tool: material}}
    calibration = AbsorbCalibration({tool: ContactModel(mu=-1.2, sigma=0.8, f_max_n=25.0, f_norm_n=25.0)}, 0.7, provenance)
    path = tmp_path / f"{tool}.json"
    path.write_text(json.dumps(calibration.to_dict(), indent=1, sort_keys=True))
    return path


def test_a_calibration_file_is_refused_for_an_object_edited_since(tmp_path):
    """A file records what its tool was calibrated as: used with that object it is kept, with the object edited it is refused."""
    import re

    from bootstrap.haptic.calibration import material_record, shipped_with_file

    catalog = _catalog_with(tmp_path)
    path = _file_for(tmp_path, "foam", material_record(catalog["foam"]))
    assert shipped_with_file(path, catalog).model_for("foam").mu == -1.2
    edited = _catalog_with(tmp_path / "edited", lambda text: re.sub(r"(?m)^youngs_modulus_pa = .*$", "youngs_modulus_pa = 2e5", text))
    with pytest.raises(BadInput) as error:
        shipped_with_file(path, edited)
    line = str(error.value)
    assert "\n" not in line and line.startswith(f"--haptic-calibration {path}: foam was calibrated as another object (youngs_modulus_pa")
    assert "200000.0 in " in line and f"calibrate-haptic foam --catalog {tmp_path / 'edited' / 'catalog'} --out FILE" in line
    assert shipped_with_file(_file_for(tmp_path, "foam", None), edited).covers("foam")  # a file from before the record
    assert shipped_with_file(path).covers("foam")  # no catalog to check against


@pytest.mark.parametrize(
    ("materials", "fragment"),
    [
        (["foam"], "provenance.materials = ['foam']: must be an object"),
        ({"foam": "box"}, "provenance.materials.foam = 'box': must be an object"),
    ],
    ids=["not-a-table", "tool-not-a-table"],
)
def test_a_calibration_file_whose_record_is_malformed_is_bad_input(tmp_path, materials, fragment):
    """A hand-edited record of what the tools were calibrated as is refused in one line naming it (it was an internal
    error, or the check silently skipped)."""
    from bootstrap.haptic.calibration import shipped_with_file

    catalog = _catalog_with(tmp_path)
    path = _file_for(tmp_path, "foam", None)
    data = json.loads(path.read_text())
    data["provenance"]["materials"] = materials
    path.write_text(json.dumps(data))
    with pytest.raises(BadInput) as error:
        shipped_with_file(path, catalog)
    assert str(error.value).startswith(f"--haptic-calibration {path}: {fragment}")


def test_a_key_missing_from_the_record_is_named_as_missing(tmp_path):
    """A record without one of the keys says the key is not there (it said ``None there``)."""
    from bootstrap.haptic.calibration import material_record, shipped_with_file

    catalog = _catalog_with(tmp_path)
    record = material_record(catalog["foam"])
    del record["mass_kg"]
    with pytest.raises(BadInput, match=r"foam was calibrated as another object \(no mass_kg there, 0\.\d+ in "):
        shipped_with_file(_file_for(tmp_path, "foam", record), catalog)
