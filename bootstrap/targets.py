"""The 3D target catalog: convex objects fixed on the table, wiped along their profile (paper 3).

One TOML file per target, ``objects/targets/<id>.toml``, validated when loaded; an invalid
one raises `BadInput` with one line naming the file, the key, the value and what is
allowed, e.g. ``objects/targets/cube.toml: height_mm = -5.0: must be in [60, 160] mm``.

A target is a prism: its profile (in the plane of the camera's view, the world x-z plane)
extruded over its depth (world y).  Profiles (widths and heights in mm, as the paper's
Table III gives them):

* ``frustum``: a trapezoid, bottom width at the table, upper width at the flat top (the
  paper's cubes);
* ``dome``: a bowl standing upside down: a flat top of the upper width (the bowl's foot)
  joined to the rim on the table (the bottom width) by a quarter ellipse on each side,
  horizontal at the foot and vertical at the rim (smooth, convex);
* ``prism3``: a triangle, bottom width and height (no upper width).

The target frame has its origin at the centre of the bottom face, x to the right (world
x), z up, y along the depth; profile points are (x, z) in metres.  The sides the wiping
task names are left, upper and right (`SIDES`): for the frustum and the dome the upper
side is the flat top and the sides are what lies left and right of it; the triangle has
two slopes, and its apex region (the part above `APEX_REGION_SHARE` of its height) is
reported as its upper side.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from bootstrap.catalog import _display, _number, _require, _show, catalog_files, catalog_hash, check_kind, check_name, load_entry
from bootstrap.errors import BadInput

DEFAULT_TARGETS_DIR: Path = Path(__file__).resolve().parent.parent / "objects" / "targets"
"""The shipped targets: ``objects/targets/`` (the paper's Table III)."""

PROFILES: tuple[str, ...] = ("frustum", "dome", "prism3")
"""Allowed values of ``profile``."""

ROLES: tuple[str, ...] = ("training", "untrained")
"""Allowed values of ``role``: demonstrated and trained on, or only met in experiment 1."""

SIDES: tuple[str, ...] = ("left", "upper", "right")
"""The sides of the wiping task, in the order it wipes them."""

APEX_REGION_SHARE: float = 2.0 / 3.0
"""The triangle's upper side: the part of its slopes above this share of its height."""

REQUIRED_KEYS: tuple[str, ...] = ("name", "profile", "role", "bottom_width_mm", "height_mm", "depth_mm", "friction")
"""Keys every target file must have."""

OPTIONAL_KEYS: tuple[str, ...] = ("upper_width_mm",)
"""``upper_width_mm``: required for a frustum and a dome, not allowed for the triangle."""

WIDTH_RANGE_MM: tuple[float, float] = (100.0, 320.0)
"""Bottom widths the arm was checked to reach over (`bootstrap.sim.target_scene`), mm."""

HEIGHT_RANGE_MM: tuple[float, float] = (60.0, 160.0)
"""Heights the arm was checked to reach over, mm."""

DEPTH_RANGE_MM: tuple[float, float] = (100.0, 300.0)
"""Depths the scene holds (the hand's pad is 120 mm long along the depth), mm."""

MIN_UPPER_WIDTH_MM: float = 60.0
"""The flat top must hold the hand's pad across it (60 mm wide), mm."""

TARGET_USAGE = "3D target files go in a folder like objects/targets/, given as --targets DIR or --untrained DIR"
"""Where target files go: the end of `bootstrap.catalog.check_kind`'s message for a target folder."""

_ELLIPSE_SEGMENTS = 24


@dataclass(frozen=True)
class TargetSpec:
    """Geometry of one 3D target, as written in its TOML file (mm), with SI helpers.

    Attributes
    ----------
    id : str
        The file's stem, e.g. ``"big_cube"``.
    name : str
        Display name, e.g. ``"big cube"``.
    profile : str
        One of `PROFILES`.
    role : str
        One of `ROLES`.
    bottom_width_mm, upper_width_mm, height_mm, depth_mm : float
        Table III's sizes and the depth; ``upper_width_mm`` is None for the triangle.
    friction : float
        Coulomb friction against the hand's pad, in (0, 2].
    source : Path
        The file the spec was read from.
    """

    id: str
    name: str
    profile: str
    role: str
    bottom_width_mm: float
    upper_width_mm: float | None
    height_mm: float
    depth_mm: float
    friction: float
    source: Path

    @cached_property
    def outline_m(self) -> np.ndarray:
        """The profile's corners and curve points (N, 2), (x, z) in metres, target frame.

        From the left bottom corner up the left side, across the top and down to the right
        bottom corner (the wiping order); a convex polygon when closed along the table.
        """
        b, h = self.bottom_width_mm / 2000.0, self.height_mm / 1000.0
        if self.profile == "prism3":
            return np.array([[-b, 0.0], [0.0, h], [b, 0.0]])
        u = self.upper_width_mm / 2000.0
        if self.profile == "frustum":
            return np.array([[-b, 0.0], [-u, h], [u, h], [b, 0.0]])
        phi = np.linspace(0.0, np.pi / 2, _ELLIPSE_SEGMENTS + 1)
        left = np.column_stack((-u - (b - u) * np.cos(phi), h * np.sin(phi)))
        right = left[::-1] * np.array([-1.0, 1.0])
        return np.vstack((left, right))

    @cached_property
    def profile_path(self) -> "ProfilePath":
        """The outline resampled at 1 mm, with arc length and side labels (see `ProfilePath`)."""
        return ProfilePath.of(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the spec: the file's keys plus ``id`` and ``source`` (str)."""
        return {
            "id": self.id,
            "name": self.name,
            "profile": self.profile,
            "role": self.role,
            "bottom_width_mm": self.bottom_width_mm,
            "upper_width_mm": self.upper_width_mm,
            "height_mm": self.height_mm,
            "depth_mm": self.depth_mm,
            "friction": self.friction,
            "source": str(self.source),
        }


@dataclass(frozen=True)
class ProfilePath:
    """A target's outline as a dense polyline with arc length, side labels and normals.

    Attributes
    ----------
    points_m : ndarray (N, 2)
        (x, z) in metres, target frame, about 1 mm apart, in the wiping order.
    arc_m : ndarray (N,)
        Arc length from the left bottom corner (m).
    normals : ndarray (N, 2)
        Outward unit normal (x, z) of the segment that ends at each point (the first point:
        the segment it starts), so an outline corner takes the normal of the edge before it.
    side : ndarray (N,) of int
        Index into `SIDES` of each point.
    """

    points_m: np.ndarray
    arc_m: np.ndarray
    normals: np.ndarray
    side: np.ndarray

    @classmethod
    def of(cls, spec: TargetSpec, step_m: float = 0.001) -> "ProfilePath":
        """``spec``'s outline resampled every ``step_m`` (m) or a little less along each edge."""
        outline = spec.outline_m
        pieces, normals = [outline[:1]], []
        for start, end in zip(outline[:-1], outline[1:]):
            length = float(np.hypot(*(end - start)))
            count = max(1, int(np.ceil(length / step_m)))
            t = np.linspace(0.0, 1.0, count + 1)[1:, None]
            pieces.append(start + t * (end - start))
            tangent = (end - start) / length
            normals.append(np.repeat([[-tangent[1], tangent[0]]], count, axis=0))
        points = np.vstack(pieces)
        normal = np.vstack((normals[0][:1], np.vstack(normals)))
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
        side = _side_labels(spec, points)
        return cls(points, arc, normal, side)


def _side_labels(spec: TargetSpec, points: np.ndarray) -> np.ndarray:
    """Side index of each dense profile point (see the module docstring)."""
    x, z = points[:, 0], points[:, 1]
    h = spec.height_mm / 1000.0
    if spec.profile == "prism3":
        upper = z >= APEX_REGION_SHARE * h - 1e-9
    else:
        upper = (np.abs(x) <= spec.upper_width_mm / 2000.0 + 1e-9) & (z >= h - 1e-9)
    side = np.where(x < 0, 0, 2)
    side[upper] = 1
    return side


def load_target(path: str | Path) -> TargetSpec:
    """Read and validate one target file.

    Raises
    ------
    BadInput
        One line naming the file, the key, the value and what is allowed.
    """
    return load_entry(path, "target", _spec_from_table)


def read_targets(directory: str | Path, option: str) -> dict[str, TargetSpec]:
    """Every ``*.toml`` of a target directory given as ``option``, keyed and sorted by id, whatever their roles.

    Raises
    ------
    BadInput
        The directory is missing, holds no ``*.toml``, or a file is invalid.
    """
    return {spec.id: spec for spec in map(load_target, catalog_files(directory, option, "target"))}


def load_targets(directory: str | Path = DEFAULT_TARGETS_DIR) -> dict[str, TargetSpec]:
    """Load every ``*.toml`` of a target directory (``--targets``), keyed and sorted by id.

    Raises
    ------
    BadInput
        The directory is missing, holds no ``*.toml``, a file is invalid, or it has no
        training target.
    """
    targets = read_targets(directory, "--targets")
    if not any(spec.role == "training" for spec in targets.values()):
        raise BadInput(f"--targets {_display(Path(directory))}: no target has role = \"training\"; the policy needs demonstrations")
    return targets


def targets_hash(targets: Mapping[str, TargetSpec]) -> str:
    """SHA-256 (hex) of the targets' files, for the run log (`bootstrap.catalog.catalog_hash`)."""
    return catalog_hash(targets)


def _spec_from_table(data: dict[str, Any], target_id: str, path: Path, where: str) -> TargetSpec:
    """Validate a parsed TOML table and build its spec; first problem found wins."""
    allowed = REQUIRED_KEYS + OPTIONAL_KEYS
    check_kind(where, "target", data, allowed, tuple(key for key in allowed if key not in ("name", "friction")), TARGET_USAGE)
    for key in data:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise BadInput(f"{where}: unknown key {key!r} (allowed: {', '.join(allowed)}){hint}")
    missing = [key for key in REQUIRED_KEYS if key not in data]
    if missing:
        names = ", ".join(repr(key) for key in missing)
        raise BadInput(f"{where}: missing key{'s' if len(missing) > 1 else ''} {names} (required: {', '.join(REQUIRED_KEYS)})")
    check_name(where, data["name"])
    for key, choices in (("profile", PROFILES), ("role", ROLES)):
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            raise BadInput(f"{where}: {key} = {_show(value)}: must be a non-empty string")
        if value not in choices:
            raise BadInput(f"{where}: {key} = {_show(value)}: must be one of {', '.join(choices)}")
    profile = data["profile"]
    numbers = {key: _number(where, key, data[key]) for key in ("bottom_width_mm", "height_mm", "depth_mm", "friction")}
    for key, (low, high) in (
        ("bottom_width_mm", WIDTH_RANGE_MM),
        ("height_mm", HEIGHT_RANGE_MM),
        ("depth_mm", DEPTH_RANGE_MM),
    ):
        value = numbers[key]
        _require(where, key, value, low <= value <= high, f"must be in [{_show(low)}, {_show(high)}] mm (the arm's checked workspace)")
    friction = numbers["friction"]
    _require(where, "friction", friction, 0.0 < friction <= 2.0, "must be in (0, 2]")
    upper: float | None = None
    if profile == "prism3":
        if "upper_width_mm" in data:
            raise BadInput(f"{where}: upper_width_mm = {_show(data['upper_width_mm'])}: a prism3 (triangle) has no upper width; remove the key")
    else:
        if "upper_width_mm" not in data:
            raise BadInput(f"{where}: missing key 'upper_width_mm' (a {profile} needs its flat top's width, mm)")
        upper = _number(where, "upper_width_mm", data["upper_width_mm"])
        bottom = numbers["bottom_width_mm"]
        _require(
            where, "upper_width_mm", upper, MIN_UPPER_WIDTH_MM <= upper <= bottom,
            f"must be in [{_show(MIN_UPPER_WIDTH_MM)}, bottom_width_mm = {_show(bottom)}] mm (convex, and the pad fits on the top)",
        )
        if profile == "dome":
            _require(where, "upper_width_mm", upper, upper < bottom, f"a dome's must be < bottom_width_mm = {_show(bottom)} mm")
    return TargetSpec(
        id=target_id,
        name=data["name"],
        profile=profile,
        role=data["role"],
        bottom_width_mm=numbers["bottom_width_mm"],
        upper_width_mm=upper,
        height_mm=numbers["height_mm"],
        depth_mm=numbers["depth_mm"],
        friction=friction,
        source=path,
    )
