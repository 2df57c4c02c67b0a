"""Tests of the 3D target catalog (paper 3's Table III): the shipped files, validation, profile geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bootstrap.errors import BadInput
from bootstrap.targets import (
    APEX_REGION_SHARE,
    DEFAULT_TARGETS_DIR,
    SIDES,
    load_target,
    load_targets,
    targets_hash,
)

TABLE_III = {
    "big_cube": (268, 217, 113, "training"),
    "small_cube": (165, 165, 130, "training"),
    "big_bowl": (300, 150, 94, "training"),
    "small_bowl": (218, 91, 99, "training"),
    "untrained_1": (270, 250, 125, "untrained"),
    "untrained_2": (202, None, 142, "untrained"),
    "untrained_3": (270, 125, 105, "untrained"),
    "untrained_4": (268, 150, 101, "untrained"),
}
"""Bottom width, upper width, height (mm) and role of the paper's Table III objects."""

TARGETS = load_targets()

VALID = {
    "name": '"cube"',
    "profile": '"frustum"',
    "role": '"training"',
    "bottom_width_mm": "200",
    "upper_width_mm": "150",
    "height_mm": "100",
    "depth_mm": "180",
    "friction": "0.4",
}


def write(directory: Path, changes: dict[str, str | None], stem: str = "cube") -> Path:
    lines = {**VALID, **changes}
    path = directory / f"{stem}.toml"
    path.write_text("".join(f"{key} = {value}\n" for key, value in lines.items() if value is not None))
    return path


@pytest.mark.parametrize("target_id", sorted(TABLE_III))
def test_shipped_targets_are_table_iii(target_id):
    """Every object of Table III ships with the paper's sizes and its role."""
    bottom, upper, height, role = TABLE_III[target_id]
    spec = TARGETS[target_id]
    assert (spec.bottom_width_mm, spec.upper_width_mm, spec.height_mm, spec.role) == (bottom, upper, height, role)


def test_shapes_as_the_issue_reads_them():
    """Cubes and untrained 1 and 3 are frustums, bowls and untrained 4 domes, untrained 2 the triangle."""
    profiles = {t: s.profile for t, s in TARGETS.items()}
    assert profiles == {
        "big_cube": "frustum", "small_cube": "frustum", "big_bowl": "dome", "small_bowl": "dome",
        "untrained_1": "frustum", "untrained_2": "prism3", "untrained_3": "frustum", "untrained_4": "dome",
    }


@pytest.mark.parametrize("target_id", sorted(TABLE_III))
def test_outline_is_convex_and_spans_the_sizes(target_id):
    """The outline closed along the table turns one way only; it spans the bottom width and the height."""
    spec = TARGETS[target_id]
    outline = spec.outline_m
    closed = np.vstack((outline, outline[:1]))
    edges = np.diff(closed, axis=0)
    cross = edges[:-1, 0] * edges[1:, 1] - edges[:-1, 1] * edges[1:, 0]
    assert np.all(cross <= 1e-12)  # clockwise in (x, z): never a turn the other way
    assert outline[:, 0].max() - outline[:, 0].min() == pytest.approx(spec.bottom_width_mm / 1000)
    assert outline[:, 1].max() == pytest.approx(spec.height_mm / 1000)


@pytest.mark.parametrize("target_id", sorted(TABLE_III))
def test_sides_partition_the_profile(target_id):
    """Left, upper and right follow each other along the profile and their lengths add up to it."""
    spec = TARGETS[target_id]
    path = spec.profile_path
    assert np.all(np.diff(path.side) >= 0)  # left, then upper, then right
    step = np.diff(path.arc_m, prepend=0.0)  # as the wipe rule weighs each point
    lengths = {name: float(step[path.side == index].sum()) for index, name in enumerate(SIDES)}
    assert sum(lengths.values()) == pytest.approx(path.arc_m[-1], abs=0.004)
    if spec.profile == "prism3":
        apex = path.points_m[path.side == 1]
        assert apex[:, 1].min() >= APEX_REGION_SHARE * spec.height_mm / 1000 - 1e-9
    else:
        assert lengths["upper"] == pytest.approx(spec.upper_width_mm / 1000, abs=0.002)


def test_dome_is_smooth_and_frustum_has_edges():
    """A dome's normal never turns by more than 4 degrees per segment; a frustum's turns at its two edges."""
    for target_id, corners in (("big_bowl", 0), ("small_bowl", 0), ("big_cube", 2), ("untrained_2", 1)):
        normals = TARGETS[target_id].profile_path.normals
        turn = np.degrees(np.abs(np.diff(np.arctan2(normals[:, 0], normals[:, 1]))))
        assert int((turn > 15).sum()) == corners, target_id


def test_hash_changes_with_a_file(tmp_path):
    """Editing a target file changes the targets' hash (the run log's config)."""
    write(tmp_path, {})
    before = targets_hash(load_targets(tmp_path))
    write(tmp_path, {"height_mm": "101"})
    assert targets_hash(load_targets(tmp_path)) != before


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"profile": '"cone"'}, 'profile = "cone": must be one of frustum, dome, prism3'),
        ({"role": '"test"'}, 'role = "test": must be one of training, untrained'),
        ({"height_mm": "-5"}, "height_mm = -5.0: must be in [60.0, 160.0] mm"),
        ({"depth_mm": "true"}, "depth_mm = true: must be a number"),
        ({"upper_width_mm": "250"}, "upper_width_mm = 250.0: must be in [60.0, bottom_width_mm = 200.0] mm"),
        ({"upper_width_mm": None}, "missing key 'upper_width_mm'"),
        ({"profile": '"prism3"'}, "a prism3 (triangle) has no upper width"),
        ({"friction": "3"}, "friction = 3.0: must be in (0, 2]"),
        ({"colour": '"red"'}, "unknown key 'colour'"),
        ({"name": None}, "missing key 'name'"),
        ({"name": '"big\\u001b[31mcube\\nx"'}, 'name = "big\\u001b[31mcube\\nx": must not hold a control character'),
        ({"name": '""'}, 'name = "": must not be empty'),
        ({"name": "7"}, "name = 7: must be a string"),
        ({"profile": '"dome"', "upper_width_mm": "200"}, "a dome's must be < bottom_width_mm"),
    ],
)
def test_bad_files_give_one_line_errors(tmp_path, changes, message):
    """Each invalid file raises BadInput with one line naming the file, the key and what is allowed."""
    path = write(tmp_path, changes)
    with pytest.raises(BadInput) as error:
        load_target(path)
    text = str(error.value)
    assert message in text and "cube.toml" in text and "\n" not in text


@pytest.mark.parametrize("depth", [50, 300, 400, 500, 1000, 20000])
def test_a_deeply_nested_value_is_one_line_bad_input(tmp_path, depth):
    """A value nested at any depth is BadInput naming the file (never a RecursionError, wherever Python's limit falls)."""
    path = write(tmp_path, {"name": "[" * depth + "1" + "]" * depth})
    with pytest.raises(BadInput) as error:
        load_target(path)
    assert "cube.toml" in str(error.value) and "\n" not in str(error.value)


@pytest.mark.parametrize("stem", ["_cube", "Cube", "c" * 101])
def test_a_stem_that_cannot_name_a_stage_is_refused(tmp_path, stem):
    """A file stem that could not be a run-log object (leading '_', capitals, over 100 characters) is BadInput."""
    with pytest.raises(BadInput, match="must be 1-100 lowercase letters"):
        load_target(write(tmp_path, {}, stem=stem))


def test_directory_errors(tmp_path):
    """A missing directory, an empty one, or one without a training target is refused with --targets named."""
    with pytest.raises(BadInput, match="--targets .*no such directory"):
        load_targets(tmp_path / "missing")
    with pytest.raises(BadInput, match="holds no"):
        load_targets(tmp_path)
    write(tmp_path, {"role": '"untrained"'})
    with pytest.raises(BadInput, match="no target has role"):
        load_targets(tmp_path)


def test_the_wiping_catalog_ignores_the_targets_folder():
    """objects/*.toml (the wiping objects) is read non-recursively: the targets' subfolder does not enter it."""
    from bootstrap.catalog import DEFAULT_CATALOG_DIR, load_catalog

    assert DEFAULT_TARGETS_DIR.parent == DEFAULT_CATALOG_DIR
    assert not set(load_catalog()) & set(TARGETS)


def test_the_two_kinds_of_folder_given_the_wrong_way_round_say_so():
    """The shipped targets given as a catalog, or the shipped objects as targets, are refused as files of the other kind."""
    from bootstrap.catalog import DEFAULT_CATALOG_DIR, load_catalog

    with pytest.raises(BadInput, match=r"big_bowl\.toml: not an object file: it has none of the keys shape, .*--catalog DIR$"):
        load_catalog(DEFAULT_TARGETS_DIR)
    with pytest.raises(BadInput, match=r"cardboard_box\.toml: not a target file: it has none of the keys profile, .*--targets DIR"):
        load_targets(DEFAULT_CATALOG_DIR)


def test_a_misspelt_key_still_names_the_key(tmp_path):
    """A target file with one misspelt key still gets the unknown-key line with its hint, not the other-kind line."""
    with pytest.raises(BadInput, match="unknown key 'deph_mm'.*did you mean 'depth_mm'"):
        load_target(write(tmp_path, {"depth_mm": None, "deph_mm": "180"}))


def test_a_target_file_begun_with_a_misspelt_key_gets_the_hint_not_the_other_kind(tmp_path):
    """A file with the name and one misspelt target key is a target file with a typo, not a file of another kind."""
    path = tmp_path / "dome.toml"
    path.write_text('name = "dome"\nhieght_mm = 90\n')
    with pytest.raises(BadInput, match="unknown key 'hieght_mm'.*did you mean 'height_mm'"):
        load_target(path)
