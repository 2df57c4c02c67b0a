"""The telemetry the haptic estimator reads: TCP positions and wrist forces over time.

Only what a real robot logs (haptic-effect-inference Sec. IV): the measured tool centre
point position and the wrist force, both in the world frame.  Nothing here assumes a
sampling rate: the paper logs at 1 kHz, this project's control loop at 60 Hz.

Sign convention: the wrist sensor reads the load the tool puts on the hand, so pressing
down on the table reads ``f_z < 0`` (`bootstrap.sim.world.World.wrist_force`) and the
normal contact force on a horizontal surface is ``-force_n[:, 2]``.

Bad samples are kept, not dropped, so that sample ``i`` of every array of an estimate
is sample ``i`` of the telemetry: a row with a NaN or an infinity in ``t_s``, ``tcp_m``
or ``force_n`` is invalid, and so is a row that one array lacks (the shorter arrays are
padded with NaN to the longest).  `HapticRecord.valid` tells which rows can be used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np


REQUIRED_KEYS = ("t_s", "tcp_m", "force_n")


def _as_float(value: Any, name: str) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"haptic record: {name} is not a numeric array ({error}): expected numbers") from None


def _rows3(value: Any, name: str) -> np.ndarray:
    """``value`` as an array (n, 3); an empty input gives (0, 3)."""
    array = _as_float(value, name)
    if array.size == 0:
        return np.empty((0, 3))
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"haptic record: {name} has shape {array.shape}: expected (T, 3)")
    return array


def _padded(array: np.ndarray, length: int) -> np.ndarray:
    if len(array) == length:
        return array
    pad = np.full((length - len(array),) + array.shape[1:], np.nan)
    return np.concatenate([array, pad])


@dataclass(frozen=True)
class HapticRecord:
    """Telemetry of one wiping motion, world frame, SI units.

    Attributes
    ----------
    t_s : (T,) sample times (s); any rate, need not be uniform.
    tcp_m : (T, 3) measured tool centre point positions (m).
    force_n : (T, 3) wrist force (N); pressing down reads ``f_z < 0``.

    The constructor copies its inputs into read-only float arrays and pads arrays that
    are shorter than the longest with NaN rows (missing samples, later counted as
    invalid).  Raises ValueError for non-numeric data or a position/force array whose
    rows do not have 3 columns.
    """

    t_s: np.ndarray
    tcp_m: np.ndarray
    force_n: np.ndarray

    def __post_init__(self) -> None:
        t = _as_float(self.t_s, "t_s").reshape(-1)
        tcp = _rows3(self.tcp_m, "tcp_m")
        force = _rows3(self.force_n, "force_n")
        length = max(len(t), len(tcp), len(force))
        for name, array in (("t_s", _padded(t, length)), ("tcp_m", _padded(tcp, length)), ("force_n", _padded(force, length))):
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, Any]) -> HapticRecord:
        """Build from a telemetry dict such as `bootstrap.skills.wiping.Telemetry.arrays`.

        Reads the keys ``t_s``, ``tcp_m`` and ``force_n`` and ignores the others.
        Raises ValueError naming a missing key.
        """
        missing = [key for key in REQUIRED_KEYS if key not in arrays]
        if missing:
            raise ValueError(f"haptic record: telemetry lacks {', '.join(missing)}: it needs {', '.join(REQUIRED_KEYS)}")
        return cls(arrays["t_s"], arrays["tcp_m"], arrays["force_n"])

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def valid(self) -> np.ndarray:
        """(T,) bool: the sample's time, position and force are all present and finite."""
        return np.isfinite(self.t_s) & np.isfinite(self.tcp_m).all(axis=1) & np.isfinite(self.force_n).all(axis=1)
