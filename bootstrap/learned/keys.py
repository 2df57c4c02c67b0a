"""The names a paper-3 run logs its stages under, and the facts its readers share (no torch).

`bootstrap.learned.run` writes these stages; the tables (`bootstrap.learned.results`) and
the figures (`bootstrap.report.mtrnn_plots`) read them without importing torch or PyBullet.
"""

from __future__ import annotations

from pathlib import Path

from bootstrap.errors import BadInput

RUN_KIND: str = "mtrnn"
"""``RunConfig.sensor`` of a paper-3 run (image, touch and joints; not a learning-cycle run)."""


def check_run_kind(run_dir: Path | str, sensor: str, paper3: bool, writer: bool = False) -> None:
    """BadInput (one line naming ``--run``) unless a run whose config names ``sensor`` is of the kind a command takes.

    ``paper3``: the command takes paper-3 (``mtrnn``) runs, else learning-cycle runs;
    ``writer``: it would resume the run (the message then says which command does).
    """
    if (sensor == RUN_KIND) == paper3:
        return
    if paper3:
        kind = f"a learning-cycle run ({sensor} sensor), not a paper-3 run"
        use = "resume it with `bootstrap campaign`" if writer else "read it with `bootstrap table`, `plot` or `evaluate`"
    else:
        kind = "a paper-3 (mtrnn) run, not a learning-cycle run"
        use = "resume it with `bootstrap mtrnn run`" if writer else "read it with `bootstrap mtrnn table`, `mtrnn plot` or `mtrnn evaluate`"
    raise BadInput(f"--run {run_dir}: {kind}; {use}{', or give another --run DIR' if writer else ''}")


MODELS: str = "models"
"""The object of the training stages ``(MODELS, 1, "cae")`` and ``(MODELS, 1, "mtrnn")``."""

INPUT_SETS: dict[str, tuple[str, ...]] = {
    "image_tactile_joint": ("image", "tactile", "joint"),
    "image_joint": ("image", "joint"),
    "tactile_joint": ("tactile", "joint"),
}
"""The input sets of Table V (experiment 2), each its own model; the first is experiment 1's policy."""

FULL_MODEL: str = next(iter(INPUT_SETS))
"""The image + tactile + joint model, the learned policy of experiment 1."""

BASELINES: tuple[str, ...] = ("teacher", "replay")
EXP1_METHODS: tuple[str, ...] = (FULL_MODEL, *BASELINES)
EXP2_METHODS: tuple[str, ...] = (*INPUT_SETS, *BASELINES)

EXP1_LEARNED: str = f"exp1_{FULL_MODEL}"
"""The stage of experiment 1's learned trials."""

CAE_FIGURE_STEPS: tuple[int, ...] = (0, 36, 72, 107)
"""The steps of a sequence that ``mtrnn plot --cae`` shows: the start, two points of the wipe, the end."""

TARGET_SETS: tuple[str, ...] = ("training", "untrained")
"""The two sets of targets, by role: experiment 2's and experiment 1's (`mtrnn evaluate --only` keeps one)."""

MAX_EVALUATION_JITTER_M: float = 0.030
"""The widest placement `bootstrap.learned.run.evaluate_run` draws (m): ours, six times the demonstrations' +-5 mm.

At +-30 mm the teacher could not reach 6 of the 24 first draws of seed 6 (they were drawn again)."""

MAX_EVALUATION_TRIALS: int = 100
"""Most trials per target of ``mtrnn evaluate --trials``."""

JITTER_ALLOWED: str = f"0-{MAX_EVALUATION_JITTER_M * 1000:g} mm (half the placements' range in x and y)"
TRIALS_ALLOWED: str = f"an integer from 1 to {MAX_EVALUATION_TRIALS} per target"
"""``mtrnn evaluate``'s ``--jitter-mm`` and ``--trials`` as their messages say them (here, where the CLI reads them without torch)."""

CS_STEP: int = 20
"""The step whose slow context a learned trial logs (``cs_step20``; the paper's Fig. 8 reads step 20)."""

FORCE_THRESHOLD_N: float = 0.1
"""The paper's wipe rule (Sec. V-C): a summed tactile force above this counts as wiping (N)."""


def stage_kind(stage: str) -> str:
    """What a stage's wall time is summed under: ``exp1`` / ``exp2`` for trials, else the stage itself."""
    return stage.split("_")[0] if stage.startswith("exp") else stage
