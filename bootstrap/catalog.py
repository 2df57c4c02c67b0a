"""The object catalog: one TOML file per wiping object, validated at the boundary.

A catalog file ``objects/<id>.toml`` holds an object's geometry and material only
(shape, size in mm, mass, Young's modulus, Poisson ratio, friction and the hidden
cleaning efficacy).  It never holds softness, amplitude or dirt level: those are
measured by the robot's skills or learned by its models (learn-to-wipe, Sec. IV).

Every file is checked when it is loaded; an invalid one raises `BadInput` with one
line naming the file, the key, the value and what is allowed, e.g.
``objects/can.toml: size_mm[2] = -5.0: must be > 0``.

Units: the files use mm (as the paper's Table I does) and SI otherwise; the
`ObjectSpec` properties ending in ``_m``, ``_m2``, ``_m3`` are SI for the simulator.
"""

from __future__ import annotations

import datetime
import difflib
import hashlib
import json
import math
import os
import re
import shlex
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

from bootstrap.errors import BadInput
from bootstrap.shapes import Shape

DEFAULT_CATALOG_DIR: Path = Path(__file__).resolve().parent.parent / "objects"
"""The shipped catalog: ``objects/`` at the repository root, next to ``bootstrap/``."""

TABLE_I_ORDER: tuple[str, ...] = (
    "sponge_s",
    "sponge_m",
    "sponge_l",
    "styrofoam_cube_s",
    "styrofoam_cube_l",
    "rolled_towel",
    "styrofoam_ball",
    "cardboard_box",
    "plastic_bottle",
    "metal_can",
    "toilet_paper",
    "foam",
)
"""Ids of the 12 objects of learn-to-wipe Table I, in the paper's row order."""

REFERENCE_OBJECT: str = "sponge_s"
"""The object the wiping action is grounded with (iteration 1); its amplitude is 1 by definition."""

SAFE_HEIGHT_MM: tuple[float, float] = (50.0, 150.0)
"""Inclusive object height range the arm may hold (mm).

The paper restricts its object set to a height and weight range "in order to prevent
damage to the robot" (learn-to-wipe, Sec. V) without giving numbers; these are ours.
"""

MAX_MASS_KG: float = 1.0
"""Heaviest object the arm may hold (kg, inclusive); see `SAFE_HEIGHT_MM`."""

MAX_SIZE_MM: float = 300.0
"""Largest extent of an object along any axis (mm, inclusive): what the arm's hand can hold.

Table I's objects measure at most 125 mm; the bound keeps the geometry the simulator
derives from sizes (areas, volumes, meshes) finite and meaningful.
"""

MAX_YOUNGS_MODULUS_PA: float = 1e12
"""Stiffest effective Young's modulus accepted (Pa, inclusive): diamond's, about 1.05e12 Pa.

Room for everything from foam (about 1e4 Pa) to glass (7e10 Pa); above it no solid
exists, and PyBullet's contact and FEM solvers crash on such values (1e308 segfaulted).
"""

MIN_SIZE_MM: float = 1.0
"""Smallest extent accepted (mm, inclusive): below it a value is metres written where mm are asked.

The largest object, 300 mm, is 0.3 m, so every size written in metres falls below it;
nothing the hand holds is thinner (the probe's mesh needs about 20 mm along the squeeze).
"""

MIN_YOUNGS_MODULUS_PA: float = 1e3
"""Softest effective Young's modulus accepted (Pa, inclusive).

The probe measures from about 1e4 Pa; below 1e3 Pa not even the largest box the hand can
hold (300 x 300 x 150 mm) keeps its shape under its 25 N grip, so no cycle could use such an
object, and a value this low is mostly kPa, MPa or GPa written where Pa are asked.
"""

MAX_FILE_BYTES: int = 64 * 1024
"""Largest catalog file read (bytes); an object's file is a few hundred bytes."""

SHAPES: tuple[str, ...] = tuple(Shape)
"""Allowed values of ``shape`` (`bootstrap.shapes.Shape`)."""

REQUIRED_KEYS: tuple[str, ...] = (
    "name",
    "shape",
    "size_mm",
    "mass_kg",
    "youngs_modulus_pa",
    "poisson_ratio",
    "friction",
    "cleaning_efficacy",
)
"""Keys every catalog file must have; no others are allowed."""

_NUMBER_KEYS: tuple[str, ...] = REQUIRED_KEYS[3:]

_ID_PATTERN = re.compile(r"[a-z0-9][a-z0-9_]{0,99}")
"""A file's stem: it becomes the object of run-log stage keys (`bootstrap.seeding.NAME_PATTERN`)."""


def is_entry_id(text: Any) -> bool:
    """Whether ``text`` is a valid catalog id (an object's or a target's file stem)."""
    return isinstance(text, str) and _ID_PATTERN.fullmatch(text) is not None


_CONTROL_CHARACTER = re.compile(r"[\x00-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""C0 and C1 control characters (newline, tab, the ESC of terminal codes) and Unicode's
bidirectional marks and overrides (which reorder a table's text on screen), refused in names."""

_MAX_PARSE_MESSAGE_CHARS = 120


@dataclass(frozen=True)
class ObjectSpec:
    """Geometry and material of one catalog object, as written in its TOML file.

    Attributes
    ----------
    id : str
        The file's stem (lowercase letters, digits, underscores), e.g. ``"sponge_s"``.
    name : str
        Display name as in the paper's Table I, e.g. ``"sponge (s)"``.
    shape : Shape
        `bootstrap.shapes.Shape` (a str enum: ``"box"``, ``"cylinder"``, ``"sphere"``, ``"tube"``).
    size_mm : tuple of float
        Dimensions in mm, meaning per shape given by `Shape.size_axes`: box ``(x, y,
        height)``, cylinder ``(diameter, height)``, sphere ``(diameter,)``, tube
        ``(outer_diameter, inner_diameter, height)``.  Height is along the axis
        normal to the table while wiping (the bottom face touches the table).
    mass_kg : float
        Mass (kg).
    youngs_modulus_pa : float
        Effective Young's modulus of the object as a whole (Pa), not of its raw
        material: it sets both the probe's soft body and the wiping contact stiffness.
    poisson_ratio : float
        Poisson ratio in [0, 0.5).
    friction : float
        Coulomb friction coefficient in (0, 2] (PyBullet multiplies both bodies').
    cleaning_efficacy : float
        Hidden ground-truth factor in [0, 1]: how readily the object takes up dirt.
    source : Path
        The file the spec was read from.
    """

    id: str
    name: str
    shape: Shape
    size_mm: tuple[float, ...]
    mass_kg: float
    youngs_modulus_pa: float
    poisson_ratio: float
    friction: float
    cleaning_efficacy: float
    source: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "shape", Shape(self.shape))

    @property
    def height_mm(self) -> float:
        """Height normal to the table (mm): box and tube ``size_mm[2]``, cylinder ``size_mm[1]``, sphere ``size_mm[0]``."""
        return self.size_mm[self.shape.height_index]

    @property
    def height_m(self) -> float:
        """Height normal to the table (m); see `height_mm`."""
        return self.height_mm / 1000.0

    @property
    def size_m(self) -> tuple[float, ...]:
        """`size_mm` in metres, same order and meaning."""
        return tuple(value / 1000.0 for value in self.size_mm)

    @property
    def radius_m(self) -> float:
        """Outer radius (m) of a cylinder, sphere or tube; ValueError for a box (use `half_extents_m`)."""
        return self.shape.radius_m(self.size_mm)

    @property
    def inner_radius_m(self) -> float:
        """Radius (m) of a tube's hole; 0.0 for the solid cylinder and sphere; ValueError for a box."""
        return self.shape.inner_radius_m(self.size_mm)

    @property
    def half_extents_m(self) -> tuple[float, float, float]:
        """Half extents (m) of the object's axis-aligned bounding box, shape (3,), object frame (z along its height).

        For a box these are the box's half extents; for round shapes ``(r, r, height / 2)``.
        """
        return self.shape.half_extents_m(self.size_mm)

    @property
    def footprint_area_m2(self) -> float:
        """Nominal area (m^2) of the bottom face that touches the table while wiping (`Shape.footprint_area_m2`).

        0.0 for a sphere: it touches a plane in a point, and its contact footprint
        follows from how far it is pressed in, which the simulator computes.
        """
        return self.shape.footprint_area_m2(self.size_mm)

    @property
    def volume_m3(self) -> float:
        """Volume (m^3) of the nominal solid."""
        return self.shape.volume_m3(self.size_mm)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the spec: the file's keys plus ``id`` and ``source`` (str)."""
        return {
            "id": self.id,
            "name": self.name,
            "shape": self.shape,
            "size_mm": list(self.size_mm),
            "mass_kg": self.mass_kg,
            "youngs_modulus_pa": self.youngs_modulus_pa,
            "poisson_ratio": self.poisson_ratio,
            "friction": self.friction,
            "cleaning_efficacy": self.cleaning_efficacy,
            "source": str(self.source),
        }


def load_object(path: str | Path) -> ObjectSpec:
    """Read and validate one catalog file.

    Parameters
    ----------
    path : str or Path
        A ``<id>.toml`` file; messages show it as given (relative to the working
        directory when it lies below it).

    Returns
    -------
    ObjectSpec

    Raises
    ------
    BadInput
        One line naming the file, the key, the value and what is allowed.
    """
    return load_entry(path, "object", _spec_from_table)


def load_entry(path: str | Path, what: str, build: Callable[[dict[str, Any], str, Path, str], Any]) -> Any:
    """Read one catalog file (`read_catalog_file`) and ``build(data, id, path, where)`` its spec.

    A value nested so deeply that rendering it for a message recurses too far is refused
    as BadInput like any other bad value.
    """
    path = Path(path)
    entry_id, where, data = read_catalog_file(path, what)
    try:
        return build(data, entry_id, path, where)
    except RecursionError:  # rendering a deeply nested value for the message
        raise BadInput(f"{where}: a value is nested too deeply ({_article(what)} {what} file is flat)") from None


def read_catalog_file(path: Path, what: str) -> tuple[str, str, dict[str, Any]]:
    """A catalog file's id (its stem, checked), its name for messages and its parsed TOML table.

    ``what`` names the kind of entry in messages ("object", "target").

    Raises
    ------
    BadInput
        A malformed id, an unreadable, huge or endless file, or invalid TOML, in one line naming the file.
    """
    where = _display(path)
    entry_id = path.stem
    if not _ID_PATTERN.fullmatch(entry_id):
        raise BadInput(
            f"{where}: {what} id {entry_id!r} (the file's stem) must be 1-100 "
            "lowercase letters, digits and underscores, starting with a letter or digit"
        )
    return entry_id, where, read_toml(path, where, what)


def read_toml(path: Path, where: str, what: str) -> dict[str, Any]:
    """A TOML file's parsed table: catalog files and sweep specs.

    UTF-8 text; a byte order mark at its start (as some Windows editors write) is
    accepted and skipped.  ``where`` names the file in messages, ``what`` the kind
    of file ("object", "target", "sweep spec").

    Raises
    ------
    BadInput
        An unreadable, huge or endless file, or invalid TOML, in one line naming the file.
    """
    raw = _read_bounded(path, where, what)
    try:
        return tomllib.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError:
        raise BadInput(f"{where}: not valid TOML: the file is not UTF-8 text") from None
    except RecursionError:
        raise BadInput(f"{where}: not valid TOML: nested too deeply") from None
    except tomllib.TOMLDecodeError as error:
        detail = str(error).splitlines()[0] if str(error) else "parse error"
        if len(detail) > _MAX_PARSE_MESSAGE_CHARS:
            # Keep tomllib's "(at line L, column C)" tail: the location matters most.
            where_in_file = re.search(r"\s*\(at (line \d+, column \d+|end of document)\)$", detail)
            tail = where_in_file.group(0) if where_in_file else ""
            keep = max(_MAX_PARSE_MESSAGE_CHARS - len(tail) - 3, 20)
            detail = detail[:keep] + "..." + tail
        raise BadInput(f"{where}: not valid TOML: {detail}") from None
    except ValueError:  # tomllib's int() of a number of more than 4300 digits
        raise BadInput(f"{where}: a number of more than 4300 digits, more than any {what} file needs") from None


def _article(word: str) -> str:
    return "an" if word[:1] in "aeiou" else "a"


def _read_bounded(path: Path, where: str, what: str = "object") -> bytes:
    """The file's bytes, reading at most `MAX_FILE_BYTES` + 1 of them (a huge or endless file is refused)."""
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_FILE_BYTES + 1)
            size = os.fstat(file.fileno()).st_size
    except OSError as error:
        raise BadInput(f"{where}: cannot read the {what} file: {error.strerror or error}") from None
    if len(raw) > MAX_FILE_BYTES:
        shown = f"{size} bytes" if size > MAX_FILE_BYTES else "endless"
        raise BadInput(f"{where}: {shown}, more than {MAX_FILE_BYTES} bytes: not {_article(what)} {what} file")
    return raw


def check_reference(
    catalog: Mapping[str, ObjectSpec], directory: str | Path | None = None, option: str = "--catalog"
) -> ObjectSpec:
    """The reference object's spec; `BadInput` (naming ``option`` and ``directory``) before any work when the catalog lacks it.

    Every wiping experiment and every run grounds its action with `REFERENCE_OBJECT`
    first (learn-to-wipe, iteration 1).
    """
    if REFERENCE_OBJECT in catalog:
        return catalog[REFERENCE_OBJECT]
    where = "the catalog" if directory is None else f"{option} {_display(Path(directory))}"
    raise BadInput(
        f"{where} lacks the reference object {REFERENCE_OBJECT} ({REFERENCE_OBJECT}.toml), "
        "with which every wiping action is grounded; add it"
    )


def load_catalog(directory: str | Path = DEFAULT_CATALOG_DIR, option: str = "--catalog") -> dict[str, ObjectSpec]:
    """Load every ``*.toml`` of a catalog directory, keyed and sorted by id.

    Parameters
    ----------
    directory : str or Path
        The catalog folder (the CLI's ``--catalog``); default the shipped one.
    option : str
        Where the folder was given, for the messages of a missing or empty folder.

    Returns
    -------
    dict of str to ObjectSpec
        In ascending id order.

    Raises
    ------
    BadInput
        The directory is missing or holds no ``*.toml``, or a file is invalid.
    """
    specs = (load_object(file) for file in catalog_files(directory, option, "object"))
    return {spec.id: spec for spec in specs}


def catalog_files(directory: str | Path, option: str, what: str) -> list[Path]:
    """The ``*.toml`` files of a catalog directory given as ``option``, in ascending stem order.

    ``what`` names the kind of entry in messages ("object", "target").  Hidden entries
    (``.name.toml``) are skipped.  Raises `BadInput` naming ``option`` and the directory
    when it is missing or holds no such file, and naming the entry when a ``*.toml`` is
    not a file (a directory, a dangling symlink, a FIFO) or ends in another case (``.TOML``):
    the user meant it as an entry.
    """
    directory = Path(directory)
    where = f"{option} {_display(directory)}"
    if not directory.is_dir():
        raise BadInput(f"{where}: {'not a directory' if directory.exists() else 'no such directory'}")
    try:
        entries = list(directory.iterdir())
    except OSError as error:
        raise BadInput(f"{where}: cannot read the directory: {error.strerror or error}") from None
    files = []
    for entry in entries:
        if entry.name.startswith(".") or entry.suffix.lower() != ".toml":
            continue  # hidden, as a shell's * skips it: an editor's lock or a copier's metadata
        if entry.suffix != ".toml":
            raise BadInput(f"{_display(entry)}: ends in {entry.suffix!r}; {what} files must end in '.toml', in lowercase: rename it")
        if not entry.is_file():
            kind = "a dangling symlink" if entry.is_symlink() and not entry.exists() else (
                "a directory" if entry.is_dir() else "a special file (a FIFO, socket or device)")
            raise BadInput(f"{_display(entry)}: {kind}, not {_article(what)} {what} file (one TOML file per {what})")
        files.append(entry)
    files.sort(key=lambda file: file.stem)
    if not files:
        raise BadInput(f"{where}: the directory holds no *.toml {what} files")
    return files


def get_object(catalog: Mapping[str, ObjectSpec], object_id: str, option: str | None = None) -> ObjectSpec:
    """Look up an object by id; ``option`` is where the id was given (``OBJECT``, ``--tool``) for the message.

    Raises
    ------
    BadInput
        For an unknown id: close ids as suggestions (difflib) and the valid ids.
    """
    if object_id in catalog:
        return catalog[object_id]
    valid = sorted(catalog)
    close = difflib.get_close_matches(str(object_id).lower(), valid, n=3, cutoff=0.6)
    hint = f": did you mean {', '.join(close)}?" if close else ""
    listing = f"(valid: {', '.join(valid)})" if valid else "(the catalog is empty)"
    where = "" if option is None else f"{option}: "
    shipped = bool(catalog) and all(map(from_shipped_catalog, catalog.values()))
    own = "; an object of your own needs a catalog folder of its own (--catalog DIR; in a sweep spec, catalog = DIR)" if shipped else ""
    raise BadInput(f"{where}unknown object {object_id!r}{hint} {listing}{own}")


def from_shipped_catalog(spec: ObjectSpec) -> bool:
    """Whether ``spec`` was read from the shipped catalog folder (`DEFAULT_CATALOG_DIR`)."""
    return Path(spec.source).resolve().parent == DEFAULT_CATALOG_DIR


def catalog_option(directory: str | Path | None) -> str:
    """`` --catalog DIR`` as the user gave it (empty for the shipped catalog), for messages that name a command to run.

    DIR is quoted for a POSIX shell where it needs it (a space), so that the command runs as written.
    """
    return "" if directory is None else f" --catalog {shlex.quote(str(directory))}"


def catalog_hash(catalog: Mapping[str, ObjectSpec]) -> str:
    """SHA-256 (hex) of the catalog's files, for the run log.

    The files are read now (not at load time) in ascending id order; each
    contributes its id, its length and its bytes, so renaming a file or moving
    bytes between files changes the hash as well as editing one.

    Raises
    ------
    BadInput
        A spec's source file can no longer be read.
    """
    digest = hashlib.sha256()
    for object_id in sorted(catalog):
        source = catalog[object_id].source
        try:
            content = Path(source).read_bytes()
        except OSError as error:
            raise BadInput(
                f"{_display(Path(source))}: cannot read the object file: {error.strerror or error}"
            ) from None
        digest.update(object_id.encode("utf-8") + b"\0")
        digest.update(str(len(content)).encode("ascii") + b"\0")
        digest.update(content)
    return digest.hexdigest()


def check_kind(where: str, what: str, data: Mapping[str, Any], allowed: tuple[str, ...], own: tuple[str, ...], usage: str) -> None:
    """BadInput when a file has a key its kind does not allow and none of its kind's ``own`` keys.

    Such a file is of another kind (a 3D target in an object folder, an object in a
    target folder, some other TOML), and saying so helps more than its first unknown key.
    An unknown key close to an allowed one is a typo in a file of this kind, left to the
    unknown-key line and its hint.  ``usage`` says which folders and options take files of
    ``what`` kind.
    """
    unknown = [key for key in data if key not in allowed]
    misspelt = any(difflib.get_close_matches(key, allowed, n=1) for key in unknown)
    if unknown and not misspelt and not any(key in data for key in own):
        keys = ", ".join(str(key) for key in data)
        keys = keys if len(keys) <= _MAX_SHOWN_CHARS else keys[: _MAX_SHOWN_CHARS - 3] + "..."
        raise BadInput(f"{where}: not {_article(what)} {what} file: it has none of the keys {', '.join(own)} (its keys: {keys}); {usage}")


OBJECT_USAGE = "object files go in a folder like objects/, given as --catalog DIR"
"""Where object files go: the end of `check_kind`'s message for an object folder."""


def _spec_from_table(data: dict[str, Any], object_id: str, path: Path, where: str) -> ObjectSpec:
    """Validate a parsed TOML table and build its spec; first problem found wins."""
    check_kind(where, "object", data, REQUIRED_KEYS, tuple(key for key in REQUIRED_KEYS if key not in ("name", "friction")), OBJECT_USAGE)
    # Unknown keys first: a misspelt key is also a missing one, and the hint helps more.
    for key in data:
        if key not in REQUIRED_KEYS:
            close = difflib.get_close_matches(key, REQUIRED_KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise BadInput(
                f"{where}: unknown key {key!r} (allowed: {', '.join(REQUIRED_KEYS)}){hint}"
            )
    missing = [key for key in REQUIRED_KEYS if key not in data]
    if missing:
        names = ", ".join(repr(key) for key in missing)
        noun = "key" if len(missing) == 1 else "keys"
        raise BadInput(f"{where}: missing {noun} {names} (required: {', '.join(REQUIRED_KEYS)})")

    name = check_name(where, data["name"])

    shape = data["shape"]
    if not isinstance(shape, str):
        raise BadInput(
            f"{where}: shape = {_show(shape)}: must be a string, one of {', '.join(SHAPES)}"
        )
    if shape not in SHAPES:
        raise BadInput(f"{where}: shape = {_show(shape)}: must be one of {', '.join(SHAPES)}")
    shape = Shape(shape)

    size_raw = data["size_mm"]
    if not isinstance(size_raw, list):
        raise BadInput(f"{where}: size_mm = {_show(size_raw)}: must be an array of numbers (mm)")
    size = tuple(_number(where, f"size_mm[{i}]", value) for i, value in enumerate(size_raw))
    axes = shape.size_axes
    if len(size) != len(axes):
        raise BadInput(
            f"{where}: size_mm = {_show(list(size))}: a {shape} needs {len(axes)} "
            f"value{'s' if len(axes) > 1 else ''} [{', '.join(axes)}] (mm)"
        )
    numbers = {key: _number(where, key, data[key]) for key in _NUMBER_KEYS}

    for i, value in enumerate(size):
        _require(where, f"size_mm[{i}]", value, value > 0, "must be > 0")
        _require(
            where, f"size_mm[{i}]", value, value >= MIN_SIZE_MM,
            f"must be >= {_show(MIN_SIZE_MM)} mm (sizes are in millimetres, not metres)",
        )
        _require(
            where, f"size_mm[{i}]", value, value <= MAX_SIZE_MM,
            f"must be <= {_show(MAX_SIZE_MM)} mm, the largest object the hand can hold",
        )
    if shape is Shape.TUBE:
        outer, inner = size[0], size[1]
        _require(
            where, "size_mm[1]", inner, inner < outer,
            f"a tube's inner_diameter must be < its outer_diameter size_mm[0] = {_show(outer)}",
        )
    mass = numbers["mass_kg"]
    _require(where, "mass_kg", mass, mass > 0, "must be > 0")
    _require(
        where, "mass_kg", mass, mass <= MAX_MASS_KG,
        f"must be <= {_show(MAX_MASS_KG)} kg, the heaviest object the arm may hold",
    )
    modulus = numbers["youngs_modulus_pa"]
    _require(where, "youngs_modulus_pa", modulus, modulus > 0, "must be > 0")
    _require(
        where, "youngs_modulus_pa", modulus, modulus >= MIN_YOUNGS_MODULUS_PA,
        f"must be >= {MIN_YOUNGS_MODULUS_PA:g} Pa, in pascals (foam is about 1e4 Pa, rubber 2e6, "
        "wood 1e10; softer, no object keeps its shape in the probe's grip)",
    )
    _require(
        where, "youngs_modulus_pa", modulus, modulus <= MAX_YOUNGS_MODULUS_PA,
        f"must be <= {MAX_YOUNGS_MODULUS_PA:g} Pa (diamond; glass is 7e10 Pa, foam 1e4 Pa)",
    )
    nu = numbers["poisson_ratio"]
    _require(where, "poisson_ratio", nu, 0.0 <= nu < 0.5, "must be in [0, 0.5)")
    friction = numbers["friction"]
    _require(where, "friction", friction, 0.0 < friction <= 2.0, "must be in (0, 2]")
    efficacy = numbers["cleaning_efficacy"]
    _require(where, "cleaning_efficacy", efficacy, 0.0 <= efficacy <= 1.0, "must be in [0, 1]")

    height_index = shape.height_index
    low, high = SAFE_HEIGHT_MM
    height = size[height_index]
    _require(
        where, f"size_mm[{height_index}]", height, low <= height <= high,
        f"the {shape}'s height must be within the arm's safe range "
        f"[{_show(low)}, {_show(high)}] mm",
    )

    return ObjectSpec(
        id=object_id,
        name=name,
        shape=shape,
        size_mm=size,
        mass_kg=mass,
        youngs_modulus_pa=modulus,
        poisson_ratio=nu,
        friction=friction,
        cleaning_efficacy=efficacy,
        source=path,
    )


def check_name(where: str, name: Any) -> str:
    """A catalog file's display ``name``: a non-empty string without control characters; else `BadInput` naming ``where``."""
    if not isinstance(name, str):
        raise BadInput(f"{where}: name = {_show(name)}: must be a string")
    if not name.strip():
        raise BadInput(f"{where}: name = {_show(name)}: must not be empty")
    if _CONTROL_CHARACTER.search(name):
        raise BadInput(
            f"{where}: name = {_show(name)}: must not hold a control character (newline, tab, "
            "terminal escape code, bidirectional override)"
        )
    return name


def _number(where: str, key: str, value: Any) -> float:
    """A finite TOML number as float; ints are accepted, bools are not."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise BadInput(f"{where}: {key} = {_show(value)}: must be a number")
    try:
        number = float(value)
    except OverflowError:  # a TOML integer of hundreds of digits
        raise BadInput(f"{where}: {key} = {_show(value)}: must be a finite number") from None
    if not math.isfinite(number):
        raise BadInput(f"{where}: {key} = {_show(number)}: must be a finite number")
    return number


def _require(where: str, key: str, value: float, ok: bool, allowed: str) -> None:
    if not ok:
        raise BadInput(f"{where}: {key} = {_show(value)}: {allowed}")


_MAX_SHOWN_CHARS = 80


def _show(value: Any) -> str:
    """Render a value as TOML spells it (strings in double quotes, true/false, arrays), cut at 80 characters."""
    text = _render(value)
    return text if len(text) <= _MAX_SHOWN_CHARS else text[: _MAX_SHOWN_CHARS - 3] + "..."


def _render(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # escapes newlines: one line
    if isinstance(value, list):
        return "[" + ", ".join(_render(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{...}"
    if isinstance(value, (datetime.date, datetime.time)):  # datetime is a date too
        return value.isoformat()
    return repr(value)


def _display(path: Path) -> str:
    """The path as given, or relative to the working directory when it lies below it."""
    if path.is_absolute():
        try:
            return str(path.relative_to(Path.cwd()))
        except ValueError:
            return str(path)
    return str(path)
