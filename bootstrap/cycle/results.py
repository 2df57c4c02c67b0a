"""A run's results from its log, read without the simulator: every finished object's records and table row;
and a campaign's object list, checked against its catalog.

Light on purpose (no PyBullet, no scikit-learn): `bootstrap table` and the analysis API
read runs through this module.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from bootstrap.catalog import TABLE_I_ORDER, ObjectSpec, get_object
from bootstrap.cycle.records import ExecutionRecord, ExploreRecord, ObjectResult
from bootstrap.errors import BadInput
from bootstrap.runlog import RunLog

DEFAULT_CAMPAIGN = TABLE_I_ORDER
"""The default campaign: the 12 objects of Table I in the paper's order, sponge_s first."""

TABLE_COLUMNS = ("object", "h_mm", "s", "a_hat", "a", "d_hat", "d", "d_truth", "periods", "trials")
"""The results table's columns (`ObjectResult.table_row`)."""


def iteration_of(log: RunLog, object_id: str) -> int:
    """The object's iteration in a run: its place in the run's order (from 1; the next one if not started)."""
    started = started_objects(log)
    if object_id in started:
        return started.index(object_id) + 1
    return len(started) + 1


def finished_objects(log: RunLog) -> list[str]:
    """Objects whose last stage is logged, in the order they were run."""
    return log.objects_done(ExecutionRecord.STAGE)


def started_objects(log: RunLog) -> list[str]:
    """Objects whose explore stage is logged, in the order they were started."""
    started: list[str] = []
    for record in log.stages(stage=ExploreRecord.STAGE):
        if record.object not in started:
            started.append(record.object)
    return started


def unfinished_objects(log: RunLog) -> list[str]:
    """Objects started (explore logged) but not finished (no execution), in run order: a run stopped part-way, or one still running."""
    done = set(finished_objects(log))
    return [object_id for object_id in started_objects(log) if object_id not in done]


def missing_note(log: RunLog) -> str | None:
    """One line for a reader of a run whose output leaves something out (None when every started object is finished).

    The results table, the evaluation and the figures hold finished objects only; a run
    killed part-way (or still running) has a started object that is in none of them, and
    a run with nothing started yet has no row at all.  The line says which, so that a
    short table is never silently short.
    """
    started = started_objects(log)
    unfinished = unfinished_objects(log)
    run = log.run_dir
    if not started:
        return f"run {run}: no object started yet, nothing to show"
    if not unfinished:
        return None
    names = ", ".join(f"{o} (iteration {started.index(o) + 1})" for o in unfinished)
    finished = len(started) - len(unfinished)
    return (
        f"run {run}: {names} started but not finished, left out ({finished} finished object"
        f"{'' if finished == 1 else 's'} shown); the campaign is still running or was stopped: running it again resumes"
    )


def check_order(log: RunLog, objects: Sequence[str]) -> None:
    """`BadInput` when taking ``objects`` in order would start an object while an earlier one is unfinished.

    An object is started once its explore stage is logged and finished once its execution
    is.  Every stage learns from all the samples logged so far, so a started object
    resumed after a later one would learn from a later iteration, and the later one
    without it: the run would equal no uninterrupted run.  The first of ``objects`` that
    is not done must therefore be the unfinished one, if there is one.
    """
    unfinished = unfinished_objects(log)
    if not unfinished:
        return
    first = unfinished[0]
    done = set(finished_objects(log))
    following = next((object_id for object_id in objects if object_id not in done), None)
    if following is None or following == first:
        return
    run = log.run_dir
    raise BadInput(
        f"run {run}: {first} (iteration {iteration_of(log, first)}) is unfinished; finish it before "
        f"starting {following} (bootstrap cycle {first} --run {run} with the run's own --catalog and "
        f"--haptic-calibration if it was given them, or {first} first in --objects), "
        "so that every iteration learns only from the ones before it"
    )


def object_results(log: RunLog) -> list[ObjectResult]:
    """Every finished object's records, in run order."""
    return [ObjectResult.load(log, obj, iteration_of(log, obj)) for obj in finished_objects(log)]


def table_rows(log: RunLog) -> list[dict[str, Any]]:
    """All finished objects' rows of the results table, in run order."""
    return [result.table_row() for result in object_results(log)]


def campaign_objects(catalog: Mapping[str, ObjectSpec], ids: Sequence[str] | None, option: str = "--objects") -> list[str]:
    """The objects of a campaign, in order, checked against ``catalog`` (None: `DEFAULT_CAMPAIGN`).

    Raises `BadInput` naming ``option`` for an empty list, an object named twice, an
    unknown id (with close names) or a catalog that lacks the default campaign's objects.
    """
    if ids is None:
        missing = [o for o in DEFAULT_CAMPAIGN if o not in catalog]
        if missing:
            raise BadInput(f"{option}: the catalog lacks {', '.join(missing)} of the default campaign; name the objects")
        return list(DEFAULT_CAMPAIGN)
    ids = list(ids)
    if not ids:
        raise BadInput(f"{option}: give at least one catalog id")
    if len(set(ids)) != len(ids):
        raise BadInput(f"{option}: names an object twice")
    return [get_object(catalog, object_id, option).id for object_id in ids]
