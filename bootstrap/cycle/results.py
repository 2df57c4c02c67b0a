"""A run's results from its log, read without the simulator: every finished object's records and table row.

Light on purpose (no PyBullet, no scikit-learn): `bootstrap table` and the analysis API
read runs through this module.
"""

from __future__ import annotations

from typing import Any

from bootstrap.catalog import TABLE_I_ORDER
from bootstrap.cycle.records import ExecutionRecord, ExploreRecord, ObjectResult
from bootstrap.runlog import RunLog

DEFAULT_CAMPAIGN = TABLE_I_ORDER
"""The default campaign: the 12 objects of Table I in the paper's order, sponge_s first."""

TABLE_COLUMNS = ("object", "h_mm", "s", "a_hat", "a", "d_hat", "d", "d_truth", "periods", "trials")
"""The results table's columns (`ObjectResult.table_row`)."""


def iteration_of(log: RunLog, object_id: str) -> int:
    """The object's iteration in a run: its place in the run's order (from 1; the next one if not started)."""
    started: list[str] = []
    for record in log.stages(stage=ExploreRecord.STAGE):
        if record.object not in started:
            started.append(record.object)
    if object_id in started:
        return started.index(object_id) + 1
    return len(started) + 1


def object_results(log: RunLog) -> list[ObjectResult]:
    """Every finished object's records, in run order."""
    return [ObjectResult.load(log, obj, iteration_of(log, obj)) for obj in log.objects_done(ExecutionRecord.STAGE)]


def table_rows(log: RunLog) -> list[dict[str, Any]]:
    """All finished objects' rows of the results table, in run order."""
    return [result.table_row() for result in object_results(log)]
