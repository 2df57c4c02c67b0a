"""Seeds: one seed at the top, every child derived by what it is for.

A stage of a run, or one purpose of a stand-alone command, draws from
``SeedSequence(seed, spawn_key=(object, iteration, stage))`` (`stage_seed`), so a
resumed run draws the same numbers as an uninterrupted one and two processes agree.
Commands outside a run use iteration 0 (`stage_rng`).
"""

from __future__ import annotations

import hashlib
import re

import numpy as np

from bootstrap.errors import BadInput

NAME_PATTERN: re.Pattern[str] = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
"""Allowed object and stage names (they become parts of telemetry file names)."""


def _name_word(name: str) -> int:
    """A stable 64-bit integer of a name (not Python's salted ``hash``)."""
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:8], "little")


def check_stage_key(object: str, iteration: int, stage: str) -> tuple[str, int, str]:
    """The key (object, iteration, stage) checked; ValueError for a malformed part."""
    for what, name in (("object", object), ("stage", stage)):
        if not isinstance(name, str) or NAME_PATTERN.fullmatch(name) is None:
            raise ValueError(
                f"{what} = {name!r}: must be 1-100 characters of letters, digits, '_', '.', "
                "'-', starting with a letter or digit"
            )
    if isinstance(iteration, bool) or not isinstance(iteration, (int, np.integer)) or iteration < 0:
        raise ValueError(f"iteration = {iteration!r}: must be an integer >= 0")
    return (object, int(iteration), stage)


SEED_ALLOWED = "an integer >= 0"
"""What a user's ``--seed`` may be, as the messages say it."""


def check_seed(seed: int) -> int:
    """A user's ``--seed``: ``seed`` if it is an integer >= 0, else `BadInput` saying so."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise BadInput(f"--seed = {seed}: must be {SEED_ALLOWED}")
    return int(seed)


def stage_seed(seed: int, object: str, iteration: int, stage: str) -> np.random.SeedSequence:
    """The seed sequence of one stage: ``SeedSequence(seed, spawn_key=(object, iteration, stage))``.

    Names enter the spawn key as the first 64 bits of their UTF-8 sha256, so the
    result is the same in every process and on every machine.  Use it as
    ``np.random.default_rng(stage_seed(...))``; spawn children from it for parts of
    a stage.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
    key = check_stage_key(object, iteration, stage)
    return np.random.SeedSequence(int(seed), spawn_key=(_name_word(key[0]), key[1], _name_word(key[2])))


def stage_rng(seed: int, object_id: str, purpose: str) -> np.random.Generator:
    """A generator for one purpose of a command outside a run: `stage_seed` with iteration 0."""
    return np.random.default_rng(stage_seed(seed, object_id, 0, purpose))
