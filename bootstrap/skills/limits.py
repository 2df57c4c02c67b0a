"""Bounds on the wiping skill's settings, the one place the CLI and the run configuration take them from.

The ``*_ALLOWED`` phrases say a bound as the messages of a bad option do (``--periods = 0: must be ...``).
"""

from __future__ import annotations

MAX_PERIODS = 50
"""Most wiping periods of one trial (about 110 s simulated): the haptic sensor re-estimates the
whole record every period, so the cost grows with the square of the periods."""

MAX_FORCE_TARGET_N = 100.0
"""Largest wiping force f0 (N): four times the paper's 25 N."""

MAX_AMPLITUDE = 5.0
"""Largest starting amplitude a0 of one `wipe`: five times the reference sponge's grounded pattern
and press (learned amplitudes span 0.4-1.5).  A sanity bound on input: already beyond about 2 the
contact force stops growing with a (the sponge, 2 periods without adaptation: 48, 28 and 37 N at
a0 = 2, 4 and 8)."""

MAX_PUSHES = 6
"""Most external pushes on the arm during one haptic scenario's motion (``bootstrap haptic --push``)."""

PERIODS_ALLOWED = f"an integer >= 1 and <= {MAX_PERIODS}"
AMPLITUDE_ALLOWED = f"a number > 0 and <= {MAX_AMPLITUDE:g}"
PUSHES_ALLOWED = f"an integer from 0 to {MAX_PUSHES}"
