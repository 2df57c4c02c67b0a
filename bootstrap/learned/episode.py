"""One wiping motion in the target scene, driven by a commander at 5 Hz, and what it records.

Every 0.2 s (a step; 108 steps, 21.6 s, as in the paper) the commander sees the measured
joint angles (7, rad), the tactile reading (12, N: the mean of the 4 samples taken at
20 Hz since the last step, the paper's averaging) and the camera frame (96 x 128 RGB),
and returns the joint angles for the next step.  The controller interpolates from the
current command to it at the control rate (20 Hz, linear, with its velocity as
feed-forward); there is no other planner.  The same loop replays a demonstration (the
commander reads its waypoints) and runs the learned policy.

Every tactile sample also logs the summed taxel force and where the pad's face was on
the target's profile, from which `bootstrap.learned.wipe_rule` decides what was wiped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from bootstrap.learned.teacher import STEP_S, STEPS
from bootstrap.sim.target_scene import TargetScene

SAMPLES_PER_STEP: int = 4
"""Tactile samples per step (20 Hz over 5 Hz), averaged into the step's reading."""


class Commander(Protocol):
    """Gives the joint angles (7,) for step t + 1 from what is sensed at step t."""

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray: ...


@dataclass
class Episode:
    """What one motion recorded.

    Attributes
    ----------
    joints : (STEPS, 7) measured joint angles at each step (rad)
    tactile : (STEPS, 12) taxel readings averaged over the step before (N)
    images : (STEPS, 96, 128, 3) uint8 camera frames, or None when not kept
    commands : (STEPS, 7) the joint angles commanded at each step for the next (rad)
    sample_force : ((STEPS - 1) * 4,) summed taxel force of each 20 Hz sample (N)
    sample_tcp_xz : ((STEPS - 1) * 4, 2) the pad's face centre at each sample, target frame (x, z), m
    sample_normal_xz : ((STEPS - 1) * 4, 2) the pad's back normal (its frame's z) in the x-z plane
    """

    joints: np.ndarray
    tactile: np.ndarray
    images: np.ndarray | None
    commands: np.ndarray
    sample_force: np.ndarray
    sample_tcp_xz: np.ndarray
    sample_normal_xz: np.ndarray

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """Telemetry arrays named ``<prefix>_<field>`` (images only when kept)."""
        out = {
            "joints": self.joints, "tactile": self.tactile, "commands": self.commands,
            "sample_force": self.sample_force, "sample_tcp_xz": self.sample_tcp_xz,
            "sample_normal_xz": self.sample_normal_xz,
        }
        if self.images is not None:
            out["images"] = self.images
        return {f"{prefix}_{name}": value for name, value in out.items()}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], prefix: str) -> "Episode":
        get = lambda name: arrays[f"{prefix}_{name}"]  # noqa: E731
        return cls(
            get("joints"), get("tactile"), arrays.get(f"{prefix}_images"), get("commands"), get("sample_force"),
            get("sample_tcp_xz"), get("sample_normal_xz"),
        )


def run_episode(
    scene: TargetScene,
    home_q: np.ndarray,
    commander: Commander,
    keep_images: bool = True,
    on_frame: Callable[[int, TargetScene], None] | None = None,
) -> Episode:
    """Run one motion of `STEPS` steps from ``home_q`` under ``commander``."""
    scene.reset_joints(home_q)
    n_taxels = 12
    joints = np.zeros((STEPS, 7))
    tactile = np.zeros((STEPS, n_taxels))
    commands = np.zeros((STEPS, 7))
    images = np.zeros((STEPS, scene.config.camera.height_px, scene.config.camera.width_px, 3), np.uint8) if keep_images else None
    sample_force = np.zeros((STEPS - 1) * SAMPLES_PER_STEP)
    sample_tcp = np.zeros((len(sample_force), 2))
    sample_normal = np.zeros((len(sample_force), 2))
    reading = np.zeros(n_taxels)
    command = np.asarray(home_q, float).copy()
    ticks = int(round(STEP_S / scene.config.control_dt_s))
    if ticks != SAMPLES_PER_STEP:
        raise ValueError(f"the control rate gives {ticks} tactile samples per step, not {SAMPLES_PER_STEP}")
    for t in range(STEPS):
        q = scene.joint_positions()
        image = scene.capture()
        joints[t], tactile[t] = q, reading
        if images is not None:
            images[t] = image
        if on_frame is not None:
            on_frame(t, scene)
        target = np.asarray(commander(t, q, reading, image), dtype=float)
        commands[t] = target
        if t == STEPS - 1:
            break
        samples = np.zeros((ticks, n_taxels))
        velocity = (target - command) / STEP_S
        for k in range(ticks):
            scene.command(command + (k + 1) / ticks * (target - command), velocity)
            scene.step()
            face, force = scene.pad_contacts()
            samples[k] = scene.taxels(face, force)
            j = t * ticks + k
            sample_force[j] = samples[k].sum()
            sample_tcp[j], sample_normal[j] = scene.pad_pose_xz()
        command = target
        reading = samples.mean(axis=0)
    return Episode(joints, tactile, images, commands, sample_force, sample_tcp, sample_normal)


class ReplayCommander:
    """Open-loop replay of joint waypoints (STEPS, 7): step t commands waypoint t + 1."""

    def __init__(self, waypoints: np.ndarray) -> None:
        self.waypoints = np.asarray(waypoints, float)

    def __call__(self, t: int, joints: np.ndarray, tactile: np.ndarray, image: np.ndarray) -> np.ndarray:
        return self.waypoints[min(t + 1, len(self.waypoints) - 1)]
