"""Tests of the object catalog: the shipped Table I objects and the file validation."""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import pytest

from bootstrap.catalog import (
    DEFAULT_CATALOG_DIR,
    MAX_MASS_KG,
    REQUIRED_KEYS,
    SAFE_HEIGHT_MM,
    SHAPES,
    TABLE_I_ORDER,
    ObjectSpec,
    catalog_hash,
    get_object,
    load_catalog,
    load_object,
)
from bootstrap.errors import BadInput

# Object heights h (mm) of learn-to-wipe Table I, in the paper's row order.
TABLE_I_HEIGHTS_MM = {
    "sponge_s": 79,
    "sponge_m": 91,
    "sponge_l": 102,
    "styrofoam_cube_s": 87,
    "styrofoam_cube_l": 91,
    "rolled_towel": 89,
    "styrofoam_ball": 100,
    "cardboard_box": 91,
    "plastic_bottle": 87,
    "metal_can": 86,
    "toilet_paper": 101,
    "foam": 91,
}

# A valid file, one TOML line per key, so a case can replace or drop single lines.
VALID_LINES = {
    "name": '"metal can"',
    "shape": '"cylinder"',
    "size_mm": "[66, 86]",
    "mass_kg": "0.05",
    "youngs_modulus_pa": "1.2e5",
    "poisson_ratio": "0.3",
    "friction": "0.3",
    "cleaning_efficacy": "0.15",
}

FILE = "objects/can.toml"


def write_object(directory: Path, lines: dict[str, str | None], stem: str = "can") -> Path:
    """Write `VALID_LINES` updated by `lines` (None drops a key) to directory/stem.toml."""
    merged = {**VALID_LINES, **lines}
    text = "".join(f"{key} = {value}\n" for key, value in merged.items() if value is not None)
    path = directory / f"{stem}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def shipped() -> dict[str, ObjectSpec]:
    return load_catalog(DEFAULT_CATALOG_DIR)


@pytest.fixture
def in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Work in tmp_path so files are given (and shown) as ``objects/<id>.toml``."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_shipped_catalog_holds_table_i_objects_sorted(shipped):
    """The shipped catalog loads the 12 Table I objects, keyed in ascending id order."""
    assert len(TABLE_I_ORDER) == 12
    assert list(TABLE_I_ORDER) == list(TABLE_I_HEIGHTS_MM)
    assert set(shipped) == set(TABLE_I_ORDER)
    assert list(shipped) == sorted(shipped)


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_shipped_object_matches_table_i_height(shipped, object_id):
    """Each shipped object's height equals Table I's h and lies in the safe range."""
    spec = shipped[object_id]
    assert spec.id == object_id
    assert spec.source.name == f"{object_id}.toml"
    assert spec.height_mm == TABLE_I_HEIGHTS_MM[object_id]
    assert spec.height_m == pytest.approx(TABLE_I_HEIGHTS_MM[object_id] / 1000.0)
    assert SAFE_HEIGHT_MM[0] <= spec.height_mm <= SAFE_HEIGHT_MM[1]
    assert 0 < spec.mass_kg <= MAX_MASS_KG


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_shipped_file_documents_effective_modulus(object_id):
    """Each shipped file says its Young's modulus is an effective one of the whole object."""
    text = (DEFAULT_CATALOG_DIR / f"{object_id}.toml").read_text()
    assert text.startswith("#")
    assert "*effective* modulus" in text


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_to_dict_is_json_and_matches_fields(shipped, object_id):
    """to_dict() survives a JSON round trip and carries every file key plus id and source."""
    spec = shipped[object_id]
    data = json.loads(json.dumps(spec.to_dict()))
    assert set(data) == set(REQUIRED_KEYS) | {"id", "source"}
    assert data["id"] == object_id
    assert tuple(data["size_mm"]) == spec.size_mm
    assert data["youngs_modulus_pa"] == spec.youngs_modulus_pa
    assert Path(data["source"]) == spec.source


@pytest.mark.parametrize(
    ("shape", "size_mm", "height_mm", "area_m2", "half_extents_m"),
    [
        ("box", "[90, 60, 79]", 79.0, 0.09 * 0.06, (0.045, 0.03, 0.0395)),
        ("cylinder", "[66, 86]", 86.0, math.pi * 0.066**2 / 4, (0.033, 0.033, 0.043)),
        ("sphere", "[100]", 100.0, 0.0, (0.05, 0.05, 0.05)),
        ("tube", "[110, 45, 101]", 101.0, math.pi * (0.11**2 - 0.045**2) / 4,
         (0.055, 0.055, 0.0505)),
    ],
)
def test_derived_geometry_per_shape(in_tmp, shape, size_mm, height_mm, area_m2, half_extents_m):
    """Height, footprint area and half extents equal the hand-computed values per shape."""
    path = write_object(in_tmp / "objects", {"shape": f'"{shape}"', "size_mm": size_mm})
    spec = load_object(path)
    assert spec.height_mm == height_mm
    assert spec.footprint_area_m2 == pytest.approx(area_m2)
    assert spec.half_extents_m == pytest.approx(half_extents_m)
    if shape == "box":
        with pytest.raises(ValueError):
            spec.radius_m
    else:
        assert spec.radius_m == pytest.approx(half_extents_m[0])
        assert spec.inner_radius_m == pytest.approx(0.0225 if shape == "tube" else 0.0)


def test_ints_are_accepted_as_floats(in_tmp):
    """Integer TOML numbers load as floats."""
    spec = load_object(write_object(in_tmp / "objects", {"mass_kg": "1", "friction": "1"}))
    assert spec.size_mm == (66.0, 86.0)
    assert all(isinstance(value, float) for value in spec.size_mm)
    assert isinstance(spec.mass_kg, float) and spec.mass_kg == 1.0


TUBE = '"tube"'
BOX = '"box"'
SPHERE = '"sphere"'
SAFE = "safe range [50.0, 150.0] mm"


def bad(case_id: str, lines: dict[str, str | None], *expected: str):
    """A bad-file case: replaced lines and the parts its message must contain."""
    return pytest.param(lines, expected, id=case_id)


BAD_CASES = [
    bad("toml-syntax", {"name": '"metal can'}, "not valid TOML", "line 1"),
    bad("missing-key", {"mass_kg": None}, "missing key 'mass_kg'", "required: name, shape"),
    bad("unknown-key", {"colour": '"red"'}, "unknown key 'colour'", "allowed: name, shape"),
    bad("misspelt-key", {"friction": None, "frixion": "0.3"},
        "unknown key 'frixion'", "did you mean 'friction'?"),
    bad("name-type", {"name": "3"}, "name = 3", "must be a string"),
    bad("name-empty", {"name": '""'}, 'name = ""', "must not be empty"),
    bad("shape-type", {"shape": "1"}, "shape = 1", "box, cylinder, sphere, tube"),
    bad("shape-unknown", {"shape": '"cone"'}, 'shape = "cone"', "box, cylinder, sphere, tube"),
    bad("size-not-array", {"size_mm": "66"}, "size_mm = 66", "array of numbers"),
    bad("size-item-string", {"size_mm": '[66, "86"]'}, 'size_mm[1] = "86"', "must be a number"),
    bad("size-item-bool", {"size_mm": "[66, true]"}, "size_mm[1] = true", "must be a number"),
    bad("mass-string", {"mass_kg": '"0.05"'}, 'mass_kg = "0.05"', "must be a number"),
    bad("friction-bool", {"friction": "true"}, "friction = true", "must be a number"),
    bad("efficacy-table", {"cleaning_efficacy": "{ value = 1 }"},
        "cleaning_efficacy = {...}", "must be a number"),
    bad("arity-cylinder", {"size_mm": "[66, 86, 3]"},
        "size_mm = [66.0, 86.0, 3.0]", "cylinder", "[diameter, height]"),
    bad("arity-box", {"shape": BOX, "size_mm": "[90, 60]"},
        "size_mm = [90.0, 60.0]", "box", "[x, y, height]"),
    bad("arity-sphere", {"shape": SPHERE, "size_mm": "[100, 100]"},
        "size_mm = [100.0, 100.0]", "[diameter]"),
    bad("arity-tube", {"shape": TUBE, "size_mm": "[110, 101]"},
        "size_mm = [110.0, 101.0]", "[outer_diameter, inner_diameter, height]"),
    bad("arity-empty", {"size_mm": "[]"}, "size_mm = []", "[diameter, height]"),
    bad("size-negative", {"size_mm": "[-66, 86]"}, "size_mm[0] = -66.0", "must be > 0"),
    bad("size-zero", {"shape": BOX, "size_mm": "[90, 0, 79]"}, "size_mm[1] = 0.0", "must be > 0"),
    bad("height-negative", {"size_mm": "[66, -5]"}, "size_mm[1] = -5.0", "must be > 0"),
    bad("size-inf", {"size_mm": "[inf, 86]"}, "size_mm[0] = inf", "finite"),
    bad("size-nan", {"size_mm": "[66, nan]"}, "size_mm[1] = nan", "finite"),
    bad("mass-zero", {"mass_kg": "0"}, "mass_kg = 0.0", "must be > 0"),
    bad("mass-negative", {"mass_kg": "-0.05"}, "mass_kg = -0.05", "must be > 0"),
    bad("mass-nan", {"mass_kg": "nan"}, "mass_kg = nan", "finite"),
    bad("mass-too-heavy", {"mass_kg": "2.5"}, "mass_kg = 2.5", f"<= {MAX_MASS_KG!r} kg"),
    bad("modulus-zero", {"youngs_modulus_pa": "0"}, "youngs_modulus_pa = 0.0", "must be > 0"),
    bad("modulus-negative", {"youngs_modulus_pa": "-1.2e5"},
        "youngs_modulus_pa = -120000.0", "must be > 0"),
    bad("modulus-in-kpa", {"youngs_modulus_pa": "10"}, "youngs_modulus_pa = 10.0", ">= 1000 Pa, in pascals"),
    bad("modulus-in-gpa", {"youngs_modulus_pa": "0.5"}, "youngs_modulus_pa = 0.5", ">= 1000 Pa"),
    bad("size-in-metres", {"size_mm": "[0.066, 86]"}, "size_mm[0] = 0.066", ">= 1.0 mm", "not metres"),
    bad("tube-hole-in-metres", {"shape": TUBE, "size_mm": "[120, 0.076, 50]"}, "size_mm[1] = 0.076", ">= 1.0 mm"),
    bad("modulus-inf", {"youngs_modulus_pa": "inf"}, "youngs_modulus_pa = inf", "finite"),
    bad("friction-zero", {"friction": "0"}, "friction = 0.0", "(0, 2]"),
    bad("friction-negative", {"friction": "-0.3"}, "friction = -0.3", "(0, 2]"),
    bad("friction-too-high", {"friction": "2.5"}, "friction = 2.5", "(0, 2]"),
    bad("tube-inner-larger", {"shape": TUBE, "size_mm": "[45, 110, 101]"},
        "size_mm[1] = 110.0", "inner_diameter must be < its outer_diameter"),
    bad("tube-inner-equal", {"shape": TUBE, "size_mm": "[110, 110, 101]"},
        "size_mm[1] = 110.0", "inner_diameter must be <"),
    bad("poisson-half", {"poisson_ratio": "0.5"}, "poisson_ratio = 0.5", "[0, 0.5)"),
    bad("poisson-negative", {"poisson_ratio": "-0.1"}, "poisson_ratio = -0.1", "[0, 0.5)"),
    bad("efficacy-high", {"cleaning_efficacy": "1.5"}, "cleaning_efficacy = 1.5", "[0, 1]"),
    bad("efficacy-negative", {"cleaning_efficacy": "-0.1"}, "cleaning_efficacy = -0.1", "[0, 1]"),
    bad("height-low-cylinder", {"size_mm": "[66, 40]"}, "size_mm[1] = 40.0", SAFE),
    bad("height-high-box", {"shape": BOX, "size_mm": "[90, 60, 200]"}, "size_mm[2] = 200.0", SAFE),
    bad("height-high-sphere", {"shape": SPHERE, "size_mm": "[160]"}, "size_mm[0] = 160.0", SAFE),
    bad("height-low-tube", {"shape": TUBE, "size_mm": "[110, 45, 20]"}, "size_mm[2] = 20.0", SAFE),
    bad("modulus-stiffer-than-diamond", {"youngs_modulus_pa": "1e13"}, "youngs_modulus_pa = 10000000000000.0", "<= 1e+12 Pa"),
    bad("modulus-huge", {"youngs_modulus_pa": "1e308"}, "youngs_modulus_pa = 1e+308", "<= 1e+12 Pa"),
    bad("size-huge", {"size_mm": "[1e308, 86]"}, "size_mm[0] = 1e+308", "<= 300.0 mm"),
    bad("size-wider-than-the-hand", {"shape": BOX, "size_mm": "[400, 60, 79]"}, "size_mm[0] = 400.0", "<= 300.0 mm"),
    bad("name-escape-code", {"name": '"can\\u001b[31m"'}, "name = ", "control character"),
    bad("name-newline", {"name": '"can\\nred"'}, "name = ", "control character"),
    bad("name-bidi-override", {"name": '"can\\u202eder"'}, "name = ", "bidirectional override"),
    bad("modulus-integer-too-large-for-a-float", {"youngs_modulus_pa": "1" + "0" * 400},
        "youngs_modulus_pa = 1000", "must be a finite number"),
    bad("modulus-of-thousands-of-digits", {"youngs_modulus_pa": "1" + "0" * 5000},
        "a number of more than 4300 digits"),
    bad("mass-date", {"mass_kg": "1979-05-27"}, "mass_kg = 1979-05-27:", "must be a number"),
    bad("friction-time", {"friction": "07:32:00"}, "friction = 07:32:00:", "must be a number"),
]


@pytest.mark.parametrize(("lines", "expected"), BAD_CASES)
def test_bad_file_raises_one_line_naming_file_key_value(in_tmp, lines, expected):
    """An invalid file raises BadInput: one line with the file, key, value and what is allowed."""
    write_object(in_tmp / "objects", lines)
    with pytest.raises(BadInput) as caught:
        load_object(FILE)
    message = str(caught.value)
    assert message.startswith(f"{FILE}: ")
    assert "\n" not in message
    for part in expected:
        assert part in message


@pytest.mark.parametrize("stem", ["Can", "metal-can", "can.v2", "dose ñ", "_can", "c" * 101])
def test_bad_file_stem_is_rejected(in_tmp, stem):
    """A stem that is not 1-100 lowercase letters, digits and underscores led by a letter or digit is BadInput naming it."""
    path = write_object(in_tmp / "objects", {}, stem=stem)
    with pytest.raises(BadInput, match="lowercase letters, digits and underscores") as caught:
        load_object(path)
    assert repr(stem) in str(caught.value)


def test_absolute_path_below_cwd_is_shown_relative(in_tmp):
    """A file given by absolute path below the working directory is shown relative to it."""
    path = write_object(in_tmp / "objects", {"friction": "3"}).resolve()
    with pytest.raises(BadInput) as caught:
        load_object(path)
    assert str(caught.value).startswith(f"{FILE}: friction = 3.0")


def test_missing_object_file_is_bad_input(in_tmp):
    """A file that does not exist is BadInput naming it."""
    with pytest.raises(BadInput, match=r"^objects/nothing\.toml: cannot read"):
        load_object("objects/nothing.toml")


def test_missing_catalog_directory_names_option_and_path(in_tmp):
    """A missing catalog directory is BadInput naming --catalog and the path."""
    with pytest.raises(BadInput, match=r"^--catalog no_such_dir: no such directory"):
        load_catalog("no_such_dir")


def test_catalog_directory_without_toml_names_option_and_path(in_tmp):
    """A catalog directory with no *.toml is BadInput naming --catalog and the path."""
    (in_tmp / "empty").mkdir()
    (in_tmp / "empty" / "notes.txt").write_text("not an object")
    with pytest.raises(BadInput, match=r"^--catalog empty: .*no \*\.toml"):
        load_catalog("empty")


def test_catalog_with_one_bad_file_names_that_file(in_tmp):
    """One invalid file makes the whole catalog BadInput, naming that file."""
    write_object(in_tmp / "objects", {}, stem="good")
    write_object(in_tmp / "objects", {"poisson_ratio": "0.7"}, stem="bad")
    with pytest.raises(BadInput, match=r"^objects/bad\.toml: poisson_ratio = 0\.7"):
        load_catalog("objects")


@pytest.mark.parametrize(
    ("make", "kind"),
    [
        (lambda path: path.mkdir(), "a directory"),
        (lambda path: path.symlink_to(path.parent / "gone.toml"), "a dangling symlink"),
        (lambda path: os.mkfifo(path), "a special file"),
    ],
    ids=["directory", "dangling-symlink", "fifo"],
)
def test_a_toml_entry_that_is_not_a_file_is_bad_input_naming_it(in_tmp, make, kind):
    """A *.toml in a catalog that is a directory, dangling symlink or FIFO is BadInput naming it, not skipped."""
    write_object(in_tmp / "objects", {}, stem="good")
    make(in_tmp / "objects" / "mine.toml")
    with pytest.raises(BadInput, match=rf"^objects/mine\.toml: {kind}\b.*, not an object file"):
        load_catalog("objects")


def test_a_file_ending_in_upper_case_toml_is_named_not_skipped(in_tmp):
    """A foam.TOML (an editor or another system's spelling) is refused naming it: skipped, its object would just be unknown."""
    write_object(in_tmp / "objects", {}, stem="good")
    (in_tmp / "objects" / "foam.TOML").write_text("")
    with pytest.raises(BadInput, match=r"^objects/foam\.TOML: ends in '\.TOML'; object files must end in '\.toml', in lowercase: rename it$"):
        load_catalog("objects")


def test_hidden_toml_files_are_skipped(in_tmp):
    """A hidden *.toml (an editor's lock, a copier's ._ metadata) is not part of the catalog."""
    write_object(in_tmp / "objects", {}, stem="good")
    (in_tmp / "objects" / "._good.toml").write_bytes(b"\x00\x05\x16\x07")
    (in_tmp / "objects" / ".#good.toml").symlink_to("root@host.123")
    assert list(load_catalog("objects")) == ["good"]


def test_known_id_is_returned(shipped):
    """get_object returns the spec of a known id."""
    assert get_object(shipped, "metal_can") is shipped["metal_can"]


def test_unknown_id_suggests_close_ids(shipped):
    """An unknown id close to known ones is BadInput suggesting them and listing the valid ids."""
    with pytest.raises(BadInput) as caught:
        get_object(shipped, "sponge_x")
    message = str(caught.value)
    assert message.startswith("unknown object 'sponge_x': did you mean ")
    suggested = message.split("did you mean ")[1].split("?")[0].split(", ")
    assert {"sponge_s", "sponge_m", "sponge_l"} >= set(suggested) and suggested
    assert "(valid: " + ", ".join(sorted(shipped)) + ")" in message


def test_unknown_id_without_close_match_lists_valid_ids(shipped):
    """An unknown id with no close match is BadInput listing every valid id."""
    with pytest.raises(BadInput) as caught:
        get_object(shipped, "qqq")
    message = str(caught.value)
    assert "did you mean" not in message
    assert message.startswith("unknown object 'qqq' (valid: " + ", ".join(sorted(shipped)) + ")")


def test_an_id_unknown_to_the_shipped_catalog_names_the_catalog_option(shipped, in_tmp):
    """An id the shipped catalog lacks says that an object of one's own needs a catalog folder (--catalog DIR); one another catalog lacks does not."""
    with pytest.raises(BadInput, match=r"\(valid: .*\); an object of your own needs a catalog folder of its own \(--catalog DIR"):
        get_object(shipped, "tape_roll", "OBJECT")
    write_object(in_tmp / "objects", {}, stem="sponge_s")
    with pytest.raises(BadInput) as caught:
        get_object(load_catalog("objects"), "tape_roll", "OBJECT")
    assert str(caught.value) == "OBJECT: unknown object 'tape_roll' (valid: sponge_s)"


def test_catalog_hash_changes_when_a_file_changes(tmp_path, shipped):
    """catalog_hash is stable for equal bytes and changes when a file is edited or renamed."""
    copy = tmp_path / "objects"
    shutil.copytree(DEFAULT_CATALOG_DIR, copy)
    original = catalog_hash(shipped)
    assert len(original) == 64
    assert catalog_hash(load_catalog(copy)) == original

    edited = copy / "metal_can.toml"
    edited.write_text(edited.read_text() + "# edited\n")
    after_edit = catalog_hash(load_catalog(copy))
    assert after_edit != original

    (copy / "metal_can.toml").rename(copy / "tin_can.toml")
    assert catalog_hash(load_catalog(copy)) not in {original, after_edit}


def test_shapes_constant_lists_the_four_shapes():
    """SHAPES names exactly the four supported shapes."""
    assert SHAPES == ("box", "cylinder", "sphere", "tube")


@pytest.mark.parametrize(
    "lines",
    [{"youngs_modulus_pa": "1e4"}, {"youngs_modulus_pa": "7e10"}, {"youngs_modulus_pa": "1e12"},
     {"shape": BOX, "size_mm": "[300, 300, 79]"}, {"name": '"[/] [bold]can[/bold]"'}],
    ids=["foam", "glass", "diamond", "hand-sized", "markup-name"],
)
def test_physical_extremes_and_any_printable_name_load(in_tmp, lines):
    """Foam to diamond moduli, a 300 mm object and a name with Rich markup characters are valid."""
    spec = load_object(write_object(in_tmp / "objects", lines))
    assert spec.name == lines.get("name", VALID_LINES["name"]).strip('"')


def test_deeply_nested_toml_is_one_line_bad_input(in_tmp):
    """TOML nested thousands deep is BadInput naming the file, not a RecursionError."""
    path = in_tmp / "objects" / "can.toml"
    path.parent.mkdir()
    path.write_text("name = " + "[" * 20000 + "]" * 20000 + "\n")
    with pytest.raises(BadInput, match=r"^objects/can\.toml: not valid TOML: nested too deeply"):
        load_object(path)


@pytest.mark.parametrize("kind", ["object", "target", "sweep spec"])
def test_a_byte_order_mark_at_the_start_of_a_toml_file_is_skipped(tmp_path, kind):
    """An object, target or sweep spec file that starts with a UTF-8 byte order mark reads as the same file without it."""
    from bootstrap.sweep.spec import EXAMPLE_SPEC, load_spec
    from bootstrap.targets import load_target

    root = Path(__file__).resolve().parent.parent
    text, load = {
        "object": ((root / "objects" / "sponge_s.toml").read_text(), load_object),
        "target": ((root / "objects" / "targets" / "big_cube.toml").read_text(), load_target),
        "sweep spec": (EXAMPLE_SPEC, load_spec),
    }[kind]
    plain, marked = tmp_path / "plain" / "sponge_s.toml", tmp_path / "marked" / "sponge_s.toml"
    for path, data in ((plain, text.encode()), (marked, b"\xef\xbb\xbf" + text.encode())):
        path.parent.mkdir()
        path.write_bytes(data)
    first, second = load(plain), load(marked)
    if kind == "sweep spec":
        assert (first.grid, first.fixed, first.lists) == (second.grid, second.fixed, second.lists)
    else:
        assert {**vars(first), "source": None} == {**vars(second), "source": None}


def test_an_oversized_file_is_refused_before_it_is_read(in_tmp):
    """A file above the size cap is BadInput naming the file, its size and the cap; a 2 GB sparse file is refused at once."""
    from bootstrap.catalog import MAX_FILE_BYTES

    path = in_tmp / "objects" / "can.toml"
    path.parent.mkdir()
    path.write_text("# " + "x" * MAX_FILE_BYTES + "\n")
    with pytest.raises(BadInput, match=rf"^objects/can\.toml: .* bytes, more than {MAX_FILE_BYTES}"):
        load_object(path)
    with open(path, "wb") as huge:
        huge.truncate(2 * 1024**3)
    with pytest.raises(BadInput, match="more than"):
        load_object(path)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('name = "foam"\nshap = "box"\n', "unknown key 'shap' (allowed: name, shape"),
        ('name = "foam"\nfrction = 0.4\n', "did you mean 'friction'?"),
    ],
    ids=["only-the-name-and-a-misspelt-key", "a-misspelt-shared-key"],
)
def test_an_object_file_begun_with_a_misspelt_key_gets_the_hint_not_the_other_kind(in_tmp, text, fragment):
    """A file with the name and a misspelt object key is an object file with a typo: the unknown-key line with its
    hint, not "not an object file" (which is for a file whose keys are another kind's)."""
    (in_tmp / "objects").mkdir()
    (in_tmp / "objects" / "foam.toml").write_text(text)
    with pytest.raises(BadInput) as caught:
        load_catalog("objects")
    assert fragment in str(caught.value) and "not an object file" not in str(caught.value)


def test_the_catalog_option_of_a_suggested_command_runs_as_written():
    """`catalog_option` gives nothing for the shipped catalog, the folder as given, and quotes one with a space."""
    import shlex

    from bootstrap.catalog import catalog_option

    assert catalog_option(None) == ""
    assert catalog_option("my_objects") == " --catalog my_objects"
    assert shlex.split(f"bootstrap calibrate-haptic pad{catalog_option('my objects')}") == [
        "bootstrap", "calibrate-haptic", "pad", "--catalog", "my objects",
    ]
