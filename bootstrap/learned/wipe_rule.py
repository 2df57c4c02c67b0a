"""The paper's wipe rule (Sec. V-C): which parts of each side the pad wiped, and which sides succeeded.

"When more than 0.1 N force is applied to the hand, it is regarded as wiping": in each
tactile sample whose summed taxel force exceeds `FORCE_THRESHOLD_N`, the stretch of the
profile under the pad's face counts as wiped: the profile points within the face's width
that lie no deeper than `FACE_CONFORM_M` below the face's plane (the soft cover conforms
to the surface; a rigid pad in Bullet touches a face only along one of its edges, so the
reported contact points alone would mark a line, not the patch a hand wipes).  A side is
wiped when more than `SUCCESS_SHARE` (2/3) of its length was marked.
"""

from __future__ import annotations

import numpy as np

from bootstrap.learned.keys import FORCE_THRESHOLD_N
from bootstrap.learned.teacher import PAD_HALF_WIDTH_M
from bootstrap.targets import SIDES, ProfilePath

SUCCESS_SHARE: float = 2.0 / 3.0
FACE_CONFORM_M: float = 0.002
"""How far below the face's plane the soft cover still touches the surface (m)."""


def wiped_points(
    profile: ProfilePath, sample_force_n: np.ndarray, sample_tcp_xz_m: np.ndarray, sample_normal_xz: np.ndarray
) -> np.ndarray:
    """Which dense profile points (N,) of bool were under the pressed pad's face in some sample.

    ``sample_tcp_xz_m`` (S, 2) is the face centre and ``sample_normal_xz`` (S, 2) the unit
    normal of the face's back (pointing away from the target), target frame.
    """
    pressed = np.asarray(sample_force_n) > FORCE_THRESHOLD_N
    centre = np.asarray(sample_tcp_xz_m)[pressed]
    normal = np.asarray(sample_normal_xz)[pressed]
    if len(centre) == 0:
        return np.zeros(len(profile.points_m), bool)
    tangent = np.column_stack((-normal[:, 1], normal[:, 0]))
    relative = profile.points_m[None, :, :] - centre[:, None, :]
    depth = np.einsum("spk,sk->sp", relative, normal)
    across = np.einsum("spk,sk->sp", relative, tangent)
    return ((depth >= -FACE_CONFORM_M) & (np.abs(across) <= PAD_HALF_WIDTH_M)).any(axis=0)


def side_coverage(
    profile: ProfilePath, sample_force_n: np.ndarray, sample_tcp_xz_m: np.ndarray, sample_normal_xz: np.ndarray
) -> dict[str, float | None]:
    """Share of each side's length wiped (`SIDES` order; None for a side the target lacks)."""
    wiped = wiped_points(profile, sample_force_n, sample_tcp_xz_m, sample_normal_xz)
    step = np.diff(profile.arc_m, prepend=profile.arc_m[0])
    out: dict[str, float | None] = {}
    for index, name in enumerate(SIDES):
        mine = profile.side == index
        total = float(step[mine].sum())
        out[name] = None if total == 0 else float(step[mine & wiped].sum() / total)
    return out


def side_success(coverage: dict[str, float | None]) -> dict[str, bool | None]:
    """Whether each side was wiped: more than 2/3 of its length (None for a missing side)."""
    return {name: None if share is None else bool(share > SUCCESS_SHARE) for name, share in coverage.items()}
