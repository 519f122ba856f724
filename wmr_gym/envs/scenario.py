"""Drawing an episode: everything random about a robot's new episode, from its seeded generator, in one place.

``EpisodeSource`` holds one robot's configuration (its reference, disturbance model, start and control period);
``draw(np_random, start, horizon_steps)`` returns an ``EpisodeSpec``: the reference tabulated at the episode's
control instants, the robot's disturbances and its initial pose. The single env keeps one source; the vector env
keeps one source and one generator per robot, so that robot i of ``reset(seed=s)`` is the single env's episode of
``reset(seed=s + i)`` draw for draw.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from wmr_gym.model.disturbances import DisturbanceModel, Disturbances
from wmr_gym.model.kinematics import pose_from_error_scalar
from wmr_gym.model.references import Reference

PAPER_INITIAL_ERROR = (0.2, 0.3, math.pi / 4.0)  # e(0) of Section 5.1: q_r(0) = (0, 0, pi/4), q(0) = (-0.2, -0.3, 0)
RANDOM_START_HALF_RANGE = (0.1, 0.1, math.pi / 8.0)  # uniform offsets (m, m, rad) around the paper's e(0)
NEAR_START_DISTANCE_M = (1e-3, 0.3)  # "near" starts: position error log-uniform between 1 mm and 30 cm
NEAR_START_HEADING_RAD = math.pi / 8.0  # ... and a heading error up to this, scaled by distance / 30 cm
STARTS = ("paper", "random", "near")


def check_start(start: object, name: str = "start") -> str:
    if not isinstance(start, str) or start not in STARTS:
        raise ValueError(f"{name} must be one of {STARTS}, got {start!r}")
    return start


@dataclass(frozen=True)
class EpisodeSpec:
    """One robot's episode as drawn at reset.

    reference_table: (horizon_steps + 1, 5) rows (x_r, y_r, theta_r, v_r, w_r) at the control instants, in m, rad,
    m/s and rad/s (read-only when shared); disturbances: the robot's; initial_pose: (x, y, theta) of its axle
    midpoint, in m and rad (the robot starts at rest).
    """

    reference_table: np.ndarray
    disturbances: Disturbances
    initial_pose: tuple[float, float, float]


class EpisodeSource:
    """One robot's episodes: its reference (its own copy, since random references keep their draw) and
    disturbance model. A deterministic reference is tabulated once and shared read-only between episodes."""

    def __init__(self, reference: Reference, disturbance_model: DisturbanceModel, control_dt_s: float) -> None:
        self.reference = reference
        self.disturbance_model = disturbance_model
        self.control_dt_s = control_dt_s
        self._deterministic_table: np.ndarray | None = None

    def copy(self) -> EpisodeSource:
        """A source for another robot: a reference of its own, the tabulated deterministic one shared."""
        twin = EpisodeSource(copy.deepcopy(self.reference), self.disturbance_model, self.control_dt_s)
        twin._deterministic_table = self._deterministic_table
        return twin

    def tabulate(self, horizon_steps: int) -> np.ndarray:
        """The reference at the control instants 0..horizon_steps, (horizon_steps + 1, 5)."""
        cached = self._deterministic_table
        if cached is not None and len(cached) == horizon_steps + 1:
            return cached  # read-only: the same trajectory every episode
        table = self.reference.tabulate(np.arange(horizon_steps + 1) * self.control_dt_s)
        if self.reference.deterministic:
            table.flags.writeable = False
            self._deterministic_table = table
        return table

    def draw(self, np_random: np.random.Generator, start: str, horizon_steps: int) -> EpisodeSpec:
        """The episode, drawn from ``np_random`` in a fixed order: the reference, the robot (under the randomized
        preset), the initial error: the paper's e(0) for ``start="paper"``; for ``"random"``, e(0) plus uniform
        offsets; for ``"near"`` (the steady-state starts of the test set), a position error of log-uniform length in
        [1 mm, 30 cm] in a uniform direction and a heading error uniform within +-pi/8 times length / 30 cm."""
        self.reference.reset(np_random)
        table = self.tabulate(horizon_steps)
        model = self.disturbance_model
        disturbances = model.draw(np_random) if model.randomized else model.fixed
        error = PAPER_INITIAL_ERROR
        if start == "random":
            # uniform(-half, half), written out: the same draws as Generator.uniform, without its array machinery
            draws = np_random.random(3).tolist()
            error = tuple(
                e + (-h + (h - -h) * u) for e, h, u in zip(error, RANDOM_START_HALF_RANGE, draws, strict=True)
            )
        elif start == "near":
            u_length, u_direction, u_heading = np_random.random(3).tolist()
            low, high = NEAR_START_DISTANCE_M
            length = low * (high / low) ** u_length
            direction = math.pi * (2.0 * u_direction - 1.0)
            heading = NEAR_START_HEADING_RAD * (length / high) * (2.0 * u_heading - 1.0)
            error = (length * math.cos(direction), length * math.sin(direction), heading)
        return EpisodeSpec(table, disturbances, pose_from_error_scalar(table[0, :3].tolist(), error))


__all__ = [
    "NEAR_START_DISTANCE_M",
    "PAPER_INITIAL_ERROR",
    "RANDOM_START_HALF_RANGE",
    "STARTS",
    "EpisodeSource",
    "EpisodeSpec",
    "check_start",
]
