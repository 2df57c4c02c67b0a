"""Bounds on the wiping skill's settings, the one place the CLI and the run configuration take them from."""

from __future__ import annotations

MAX_PERIODS = 50
"""Most wiping periods of one trial (about 110 s simulated): the haptic sensor re-estimates the
whole record every period, so the cost grows with the square of the periods."""

MAX_FORCE_TARGET_N = 100.0
"""Largest wiping force f0 (N): four times the paper's 25 N."""
