"""A sweep's folder: its manifest and the truthful status of every point.

``DIR/sweep.json`` (the manifest) records the spec the sweep was started with, each
point's settings and run folder (``DIR/runs/<name>``), and the points that failed with
their one-line reason.  Only the process that runs the sweep writes it, each time
something changes, atomically (`bootstrap.files.write_atomically`), so a kill leaves
the last complete version.  What is *done* is never taken from the manifest: each
run folder's own log says which objects finished, and its lease says whether a live
process is running it.  So a point's status is

* ``done``: its log has every one of its objects finished;
* ``running``: a process holds its run's lock (on this host the kernel says so; on
  another host its lease row names that host, see `running_holder`);
* ``failed``: the manifest records a failure since its last attempt (with the reason);
* ``pending``: anything else (not started, or part done and resumable).

A spec may change between runs of the same folder only by adding seeds.
"""

from __future__ import annotations

import json
import os
import socket
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bootstrap import __version__
from bootstrap.cycle.results import finished_objects
from bootstrap.errors import BadInput
from bootstrap.files import is_temporary_of, write_atomically
from bootstrap.records import RecordError, from_jsonable
from bootstrap.runlog import DATABASE_NAME, RunLog
from bootstrap.runlog.database import connect_read_only
from bootstrap.runlog.lease import read_holder
from bootstrap.sweep.grid import Point
from bootstrap.sweep.spec import SweepSpec

MANIFEST_NAME = "sweep.json"
"""File name of the manifest inside a sweep's folder."""

MANIFEST_KIND = "wipe-bootstrap sweep"
MANIFEST_FORMAT = 1

STATUSES: tuple[str, ...] = ("done", "failed", "running", "pending")


@dataclass
class Manifest:
    """The contents of ``sweep.json`` (see the module docstring)."""

    sweep_id: str
    spec: dict[str, Any]
    spec_file: str
    package_version: str
    points: list[dict[str, Any]]
    """One dict per point, in grid order: name, run (relative folder), settings, objects."""
    failures: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Point name -> reason, host, at (time.time()), of its last failed attempt."""
    created_at: float = 0.0

    def to_json(self) -> str:
        data = {"kind": MANIFEST_KIND, "format": MANIFEST_FORMAT, **self.__dict__}
        return json.dumps(data, indent=1, sort_keys=False)


@dataclass(frozen=True)
class _SpecShape:
    """What `Manifest.spec` holds (`SweepSpec.to_dict`), for checking a manifest that is read."""

    grid: dict[str, list[Any]]
    fixed: dict[str, Any]
    lists: dict[str, list[str]]


@dataclass(frozen=True)
class _PointShape:
    """What each of `Manifest.points` holds."""

    name: str
    run: str
    settings: dict[str, Any]
    objects: list[str]


@dataclass(frozen=True)
class _FailureShape:
    """What each of `Manifest.failures` holds."""

    reason: str
    host: str
    at: float


def manifest_path(sweep_dir: Path) -> Path:
    """``<sweep_dir>/sweep.json``."""
    return Path(sweep_dir) / MANIFEST_NAME


def read_manifest(sweep_dir: Path | str) -> Manifest:
    """The manifest of a sweep's folder; `BadInput` when there is none or it is damaged."""
    path = manifest_path(Path(sweep_dir))
    if not path.is_file():
        # the hint only where `sweep run` would take the folder: one that does not exist yet, or an empty one
        empty = not Path(sweep_dir).exists() or (Path(sweep_dir).is_dir() and not any(Path(sweep_dir).iterdir()))
        hint = f"; start one with `bootstrap sweep run SPEC --out {sweep_dir}`" if empty else ""
        raise BadInput(f"{sweep_dir}: not a sweep folder (no {MANIFEST_NAME}{hint})")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise BadInput(f"{path}: damaged manifest ({error})") from None
    if not isinstance(data, dict) or data.get("kind") != MANIFEST_KIND or data.get("format") != MANIFEST_FORMAT:
        raise BadInput(f"{path}: not a manifest of format {MANIFEST_FORMAT} of a {MANIFEST_KIND}")
    try:
        manifest = from_jsonable(Manifest, {key: value for key, value in data.items() if key not in ("kind", "format")}, "manifest")
        from_jsonable(_SpecShape, manifest.spec, "manifest.spec")
        seen: dict[str, set[str]] = {"name": set(), "run": set()}
        for i, entry in enumerate(manifest.points):
            from_jsonable(_PointShape, entry, f"manifest.points[{i}]")
            run = Path(entry["run"])
            if run.is_absolute() or ".." in run.parts:
                raise RecordError(f"manifest.points[{i}].run = {entry['run']!r}: not a folder inside the sweep's")
            seed = entry["settings"].get("seed")
            if not isinstance(seed, int) or isinstance(seed, bool):
                raise RecordError(f"manifest.points[{i}].settings.seed = {seed!r}: every point needs an integer seed")
            for key in seen:
                if entry[key] in seen[key]:
                    raise RecordError(f"manifest.points[{i}].{key} = {entry[key]!r}: a second point of that {key}")
                seen[key].add(entry[key])
        for name, failure in manifest.failures.items():
            from_jsonable(_FailureShape, failure, f"manifest.failures.{name}")
    except RecordError as error:
        raise BadInput(f"{path}: damaged manifest ({error})") from None
    return manifest


def write_manifest(sweep_dir: Path, manifest: Manifest) -> None:
    """Replace the manifest atomically."""
    write_atomically(manifest_path(sweep_dir), manifest.to_json().encode("utf-8"))


def spec_differences(stored: dict[str, Any], requested: dict[str, Any]) -> list[str]:
    """What differs between two specs (`SweepSpec.to_dict`), one phrase each; seeds may only be added."""
    found = []
    old_keys, new_keys = list(stored.get("grid", {})), list(requested.get("grid", {}))
    if set(old_keys) == set(new_keys) and old_keys != new_keys:
        found.append(f"[grid] keys in the order {', '.join(new_keys)} (the sweep has {', '.join(old_keys)})")
    for section in ("grid", "fixed", "lists"):
        old, new = stored.get(section, {}), requested.get(section, {})
        for key in list(old) + [k for k in new if k not in old]:
            before, after = old.get(key), new.get(key)
            if section == "grid" and key == "seed" and before is not None and after is not None:
                removed = [seed for seed in before if seed not in after]
                if removed:
                    found.append(f"[grid] seed drops {removed} (seeds may only be added)")
                continue
            if before != after:
                shown = lambda v: "absent" if v is None else json.dumps(v)  # noqa: E731
                found.append(f"[{section}] {key} = {shown(after)} (the sweep has {shown(before)})")
    return found


def open_sweep(sweep_dir: Path, spec: SweepSpec, points: list[Point]) -> Manifest:
    """Create the sweep's folder and manifest, or check ``spec`` against the stored one and add new points.

    Raises `BadInput` naming the differences when the folder holds another spec (more
    seeds are allowed), or when ``sweep_dir`` is not a folder.
    """
    sweep_dir = Path(sweep_dir)
    if sweep_dir.exists() and not sweep_dir.is_dir():
        raise BadInput(f"--out {sweep_dir}: exists and is not a directory")
    requested = spec.to_dict()
    entries = [{"name": p.name, "run": p.run, "settings": p.settings, "objects": list(p.objects)} for p in points]
    if manifest_path(sweep_dir).exists():
        manifest = read_manifest(sweep_dir)
        differences = spec_differences(manifest.spec, requested)
        if differences:
            raise BadInput(
                f"{spec.source}: differs from the sweep in {sweep_dir}: {'; '.join(differences)}: "
                "run the same spec (more seeds allowed) or choose a new --out DIR"
            )
        manifest.spec, manifest.spec_file = requested, spec.source
        known = {entry["name"] for entry in manifest.points}
        manifest.points += [entry for entry in entries if entry["name"] not in known]
    else:
        left = [entry for entry in (os.listdir(sweep_dir) if sweep_dir.is_dir() else ()) if not is_temporary_of(entry, MANIFEST_NAME)]
        if left:  # a first manifest's temporary, left by a kill before its rename, is no one else's file
            raise BadInput(f"--out {sweep_dir}: exists, is not empty and holds no {MANIFEST_NAME}: choose an empty or new folder")
        sweep_dir.mkdir(parents=True, exist_ok=True)
        manifest = Manifest(uuid.uuid4().hex, requested, spec.source, __version__, entries, {}, time.time())
    write_manifest(sweep_dir, manifest)
    return manifest


def _kernel_lock_pid(folder: Path) -> int | None:
    """The pid holding an flock on ``folder`` on this host, from Linux's lock table (None: no lock, or no table).

    Reading ``/proc/locks`` takes no lock, so it can never make a writer's own
    ``flock(LOCK_EX | LOCK_NB)`` fail, as a probe that tried the lock itself could.
    """
    try:
        info = folder.stat()
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return None
    device = f"{os.major(info.st_dev):02x}:{os.minor(info.st_dev):02x}:{info.st_ino}"
    for line in lines:
        fields = line.split()
        if len(fields) >= 6 and fields[1] == "FLOCK" and fields[5] == device:
            return int(fields[4])
    return None


def running_holder(run_dir: Path) -> str | None:
    """Who is running a point's campaign, as "pid N on HOST", or None.

    A run's writer holds a kernel lock on its folder (`bootstrap.runlog.lease`). On this
    host the kernel's lock table says whether it is held (and by whom); a writer on
    another host does not show there, so a lease row naming another host counts as
    running (a crashed remote writer leaves its row until the next writer replaces it).
    """
    db_path = run_dir / DATABASE_NAME
    if not db_path.is_file():
        return None
    here = socket.gethostname()
    pid = _kernel_lock_pid(run_dir)
    if pid is not None:
        return f"pid {pid} on {here}"
    try:
        connection = connect_read_only(db_path)
        try:
            holder = read_holder(connection)
        finally:
            connection.close()
    except Exception:  # a database being created, or damaged: no writer to report
        return None
    if holder is None or holder.hostname == here:
        return None
    return f"pid {holder.pid} on {holder.hostname}"


def objects_finished(run_dir: Path) -> list[str]:
    """The objects a run's log has finished (empty when there is no log yet)."""
    if not (run_dir / DATABASE_NAME).is_file():
        return []
    log = RunLog.read(run_dir)
    try:
        return finished_objects(log)
    finally:
        log.close()


@dataclass(frozen=True)
class PointStatus:
    """The truthful state of one point (see the module docstring)."""

    name: str
    status: str
    objects_done: int
    objects_total: int
    reason: str | None
    run: str
    settings: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def point_status(sweep_dir: Path, entry: dict[str, Any], failures: dict[str, dict[str, Any]]) -> PointStatus:
    """The status of the manifest's point ``entry``."""
    run_dir = Path(sweep_dir) / entry["run"]
    objects = entry["objects"]
    try:
        finished = set(objects_finished(run_dir))
    except BadInput as error:  # a damaged run log: the point cannot be done
        finished, failure = set(), {"reason": str(error)}
    else:
        failure = failures.get(entry["name"])
    done = sum(1 for o in objects if o in finished)
    reason = None
    if done == len(objects):
        status = "done"
    elif (holder := running_holder(run_dir)) is not None:
        status, reason = "running", holder
    elif failure is not None:
        status, reason = "failed", failure["reason"]
    else:
        status = "pending"
    return PointStatus(entry["name"], status, done, len(objects), reason, entry["run"], entry["settings"])


@dataclass(frozen=True)
class SweepStatus:
    """Every point's status and the counts per status."""

    sweep_dir: str
    points: tuple[PointStatus, ...]

    @property
    def counts(self) -> dict[str, int]:
        """Points per status, in `STATUSES` order."""
        return {status: sum(1 for p in self.points if p.status == status) for status in STATUSES}

    def incomplete_note(self, shown: int = 5) -> str | None:
        """One line for a reader of the sweep's results when points are not done (None when all are).

        `sweep table` and `sweep plot` aggregate every finished object of every point, so
        a failed, running or pending point contributes the objects it finished and lacks
        the others: the line names such points (the first ``shown``) with their state.
        """
        waiting = [p for p in self.points if p.status != "done"]
        if not waiting:
            return None
        names = ", ".join(f"{p.name} {p.status} ({p.objects_done}/{p.objects_total} objects)" for p in waiting[:shown])
        more = f" and {len(waiting) - shown} more" if len(waiting) > shown else ""
        return (
            f"sweep {self.sweep_dir}: {len(waiting)} of {len(self.points)} points not done, only their finished objects "
            f"are in: {names}{more}; see `bootstrap sweep status {self.sweep_dir}`"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON form (`sweep status --json`): sweep, counts, points."""
        return {"sweep": self.sweep_dir, "counts": self.counts, "points": [p.to_dict() for p in self.points]}


def sweep_status(sweep_dir: Path | str) -> SweepStatus:
    """The status of every point of a sweep's folder, from the run logs and the manifest."""
    manifest = read_manifest(sweep_dir)
    return SweepStatus(
        str(Path(sweep_dir)), tuple(point_status(Path(sweep_dir), entry, manifest.failures) for entry in manifest.points)
    )
