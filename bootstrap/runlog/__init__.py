"""The resumable experiment log: one run folder, one SQLite database, one writer.

``RunLog.open(run_dir, config)`` creates or resumes a run under its `RunConfig`;
every finished stage is one transaction keyed by (object, iteration, stage) with a
JSON payload and optional telemetry arrays; each stage draws from the run seed and
its key (`bootstrap.seeding`).  See `bootstrap.runlog.log` for the guarantees and
`bootstrap.runlog.database` for the schema.
"""

from bootstrap.runlog.config import RunConfig, compare
from bootstrap.runlog.database import DATABASE_NAME, SCHEMA_VERSION, TELEMETRY_DIR_NAME, check_run_folder
from bootstrap.runlog.lease import Lease, LeaseHolder, LeaseLost, acquire
from bootstrap.runlog.log import RunLog, StageAlreadyRecorded, StageRecord

__all__ = [
    "DATABASE_NAME",
    "SCHEMA_VERSION",
    "TELEMETRY_DIR_NAME",
    "Lease",
    "LeaseHolder",
    "LeaseLost",
    "RunConfig",
    "RunLog",
    "StageAlreadyRecorded",
    "StageRecord",
    "acquire",
    "check_run_folder",
    "compare",
]
