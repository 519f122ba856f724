"""The native vector env: N WMRTrack robots in one pymunk Space, everything else in NumPy."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from wmr_gym.envs.config import ConfiguredEnv, TrackConfig
from wmr_gym.envs.observation import (
    DOMAIN_C1,
    INFO_NAMES,
    POSITION_BOUND_LOST_DISTANCES,
    FeatureInputs,
    action_rate,
    extra_feature_values,
    integrate_error,
    tracking_reward,
)
from wmr_gym.envs.scenario import EpisodeSource, check_start
from wmr_gym.envs.track import preview_rows, reference_ahead_steps, reference_preview_steps
from wmr_gym.model.actuators import limit_wheel_setpoints, pi_step
from wmr_gym.model.checks import REAL_TYPES, options_dict, refuse_masked, whole
from wmr_gym.model.kinematics import domain_15, error_in_robot_frame, error_state
from wmr_gym.model.ops import ArrayOps, stack_columns
from wmr_gym.model.sensors import encoder_angle, gyro_rate, odometry_step
from wmr_gym.physics import BatchRobotPhysics, Plant
from wmr_gym.registration import EPISODE_STEPS_LIMIT, MAX_EPISODE_STEPS, NUM_ENVS_LIMIT, TABLE_ROWS_LIMIT

VECTOR_RESET_OPTIONS = ("start", "reset_mask", "episode_steps")  # the keys reset(options=...) takes
INFO_KEYS = INFO_NAMES  # the single env's info keys (wmr_gym.envs.observation.INFO_KEYS gives their units)
MASK_KEYS = tuple(f"_{key}" for key in INFO_KEYS)


def _autoreset_mode(autoreset_mode: Any) -> AutoresetMode:
    """The vector env's autoreset mode: NEXT_STEP or SAME_STEP, given as the enum or its name or value."""
    by_name = {m.name.lower(): m for m in AutoresetMode} | {m.value.lower(): m for m in AutoresetMode}
    if isinstance(autoreset_mode, str) and autoreset_mode.lower() in by_name:
        mode = by_name[autoreset_mode.lower()]
    else:
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError as exc:
            raise ValueError(
                f"autoreset_mode must be AutoresetMode.NEXT_STEP or SAME_STEP (or 'next_step', 'same_step'), "
                f"got {autoreset_mode!r}"
            ) from exc
    if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {mode}")
    return mode


class WMRTrackVectorEnv(ConfiguredEnv, VectorEnv):
    """N robots of ``WMRTrackEnv`` stepped together: ``gym.make_vec("WMRTrack-v0", num_envs=N)``.

    Robot i is the single env with seed ``seed + i``: the same reference, robot, start, physics and sensors,
    with all N chassis in one pymunk Space read and written through ``pymunk.batch``, and the command stage, PI
    loops, motors, sensors, observation and reward computed on arrays by the same elementwise functions the
    single env runs on floats. Each robot keeps its own ``EpisodeSource`` (its reference) and random generator
    (``robot_np_random[i]``), so that every random draw comes in the single env's order.

    Arguments are those of ``WMRTrackEnv`` (reference, start, disturbance, robot parameters, ...) plus
    ``num_envs``, ``max_episode_steps`` (the env truncates by itself, 2,000 by default) and ``autoreset_mode``:
    ``NEXT_STEP`` (the default: the step after an episode ends resets that robot, ignores its action and returns
    its first observation with reward 0) or ``SAME_STEP`` (the ending step returns the new episode's first
    observation; the last one is in ``infos["final_obs"]`` and its info in ``infos["final_info"]``).
    ``reset(options={"reset_mask": mask})`` resets only the robots in the boolean mask;
    ``reset(options={"episode_steps": steps})`` truncates the episodes that this reset starts after ``steps[i]``
    steps (whole numbers from 1 to ``max_episode_steps``, one a robot) instead of ``max_episode_steps``; the
    episodes after them have the full length. Training staggers the robots' first episodes with it, so that a batch
    of robots started together does not stay in step (``wmr_gym.rl.sb3.WMRTrackSB3VecEnv``).

    ``infos`` hold the single env's keys (see ``INFO_KEYS``), batched along the first axis, each with its
    ``_key`` mask. Rendering is not supported (render one robot with the single env).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = MAX_EPISODE_STEPS,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        num_envs = whole("num_envs", num_envs, 1, NUM_ENVS_LIMIT)  # a whole-valued float too, as the seeds
        # -1: no time limit, as gym.make(..., max_episode_steps=-1) gives the single env (the reference is tabulated
        # for MAX_EPISODE_STEPS and sampled beyond)
        self.time_limited = not (isinstance(max_episode_steps, REAL_TYPES) and max_episode_steps == -1)
        max_episode_steps = whole("max_episode_steps (-1: no limit)", MAX_EPISODE_STEPS if max_episode_steps is None
                                  or not self.time_limited else max_episode_steps, 1, EPISODE_STEPS_LIMIT)  # fmt: skip
        mode = _autoreset_mode(autoreset_mode)
        if render_mode is not None:
            raise ValueError(f"render_mode must be None for the vector env (render a single env), got {render_mode!r}")
        n = int(num_envs)
        config = TrackConfig.from_kwargs(**env_kwargs)
        if not config.reference.deterministic and n * (max_episode_steps + 1) > TABLE_ROWS_LIMIT:  # before allocating
            raise ValueError(f"num_envs * (max_episode_steps + 1) must be at most {TABLE_ROWS_LIMIT:,} for a random "
                             f"reference (a table a robot, 40 B a row), got {n} * {max_episode_steps + 1}")  # fmt: skip
        self.num_envs = n
        self.max_episode_steps = int(max_episode_steps)
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.render_mode = None
        self.adopt(config)  # params, reference, start, the command limits, the observation layout
        p = self.params
        high = config.observation_high
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.single_observation_space = spaces.Box(-high, high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._action_scale = np.array([self.max_linear_speed_m_per_s, self.max_angular_speed_rad_per_s])
        self.physics = BatchRobotPhysics(p, n)
        self._ahead_steps = reference_ahead_steps(p.control_dt_s) if "reference_ahead" in self.extra_observations else 0
        self._preview_steps = reference_preview_steps(p.control_dt_s, self.extra_observations)

        # one episode source per robot (its own reference) and one generator, seeded as the single env seeds its own
        first = EpisodeSource(config.reference, config.disturbance_model, p.control_dt_s)
        # the reference tabulated at the control instants: one read-only table for every robot when it is
        # deterministic (the circle, ...), one per robot and episode otherwise
        self._shared_table = first.tabulate(self.max_episode_steps) if config.reference.deterministic else None
        self.episode_sources = [first] + [first.copy() for _ in range(n - 1)]
        self.robot_np_random: list[np.random.Generator | None] = [None] * n
        self._plants: list[Plant | None] = [None] * n
        self._robot_disturbances: list[Any] = [None] * n
        self._tables = np.zeros((0 if self._shared_table is not None else n, self.max_episode_steps + 1, 5))
        self._steps = np.zeros(n, dtype=np.int64)
        self._limits = np.full(n, self.max_episode_steps, dtype=np.int64)  # where each robot's episode truncates
        self._pi_integral = np.zeros((n, 2))
        self._last_action = np.zeros((n, 2))
        self._command = np.zeros((n, 2))
        self._setpoints = np.zeros((n, 2))
        self._voltages = np.zeros((n, 2))
        self._measured = np.zeros((n, 2))
        self._encoder_angles = np.zeros((n, 2))
        self._heading = np.zeros(n)
        self._odometry = np.zeros((n, 3))
        self._supply_scale = np.ones(n)
        self._counts = np.zeros(n)
        self._gyro_bias = np.zeros(n)
        self._gyro_noise = np.zeros(n)
        self._push_probability = np.zeros(n)
        self._push_impulse = np.zeros(n)
        self._uses_odometry = np.zeros(n, dtype=bool)
        self._delay = np.zeros(n, dtype=np.int64)
        self._history = np.zeros((1, n, 2))  # commands of the last periods, for actuation delays
        self._autoreset = np.zeros(n, dtype=bool)
        self._initialised = np.zeros(n, dtype=bool)  # robots that have had a first reset
        self._rows = np.arange(n)
        self._error_integral = np.zeros((n, 2))
        self._any_pushes = self._any_sensors = False  # whether any robot has pushes, encoders or odometry

    # Per-robot reset ---------------------------------------------------------------------------------------
    def _robot_rng(self, i: int, seed: int | None) -> np.random.Generator:
        """Robot i's generator, (re)seeded as ``gym.Env.reset(seed=...)`` seeds a single env's ``np_random``."""
        if seed is not None:
            self.robot_np_random[i], _ = seeding.np_random(seed)
        elif self.robot_np_random[i] is None:
            self.robot_np_random[i], _ = seeding.np_random()
        rng = self.robot_np_random[i]
        assert rng is not None
        return rng

    def _reset_robot(self, i: int, seed: int | None, start: str) -> None:
        spec = self.episode_sources[i].draw(self._robot_rng(i, seed), start, self.max_episode_steps)
        if self._shared_table is None:
            self._tables[i] = spec.reference_table
        d = spec.disturbances
        plant = self._plants[i]
        if d is not self._robot_disturbances[i] or plant is None:
            plant = Plant.build(self.params, d)
            self._robot_disturbances[i], self._plants[i] = d, plant
        pose = spec.initial_pose
        self.physics.set_robot(i, plant, pose)
        self._steps[i] = 0
        self._limits[i] = self.max_episode_steps
        self._pi_integral[i] = self._last_action[i] = self._command[i] = 0.0
        self._setpoints[i] = self._voltages[i] = self._measured[i] = self._encoder_angles[i] = 0.0
        self._heading[i] = pose[2]
        self._odometry[i] = pose
        self._supply_scale[i] = d.supply_voltage_scale
        self._counts[i] = d.encoder_counts_per_rev
        self._gyro_bias[i] = d.gyro_bias_rad_per_s
        self._gyro_noise[i] = d.gyro_noise_std_rad_per_s
        self._push_probability[i] = -math.expm1(-d.push_rate_per_s * self.params.control_dt_s)
        self._push_impulse[i] = d.push_impulse_n_s
        self._uses_odometry[i] = d.pose_source == "odometry"
        self._delay[i] = d.actuation_delay_steps
        if d.actuation_delay_steps >= len(self._history):
            grown = np.zeros((d.actuation_delay_steps + 1, self.num_envs, 2))
            grown[: len(self._history)] = self._history
            self._history = grown
        self._history[:, i] = 0.0
        self._autoreset[i] = False
        self._initialised[i] = True
        self._error_integral[i] = 0.0

    def _reset_robots(self, rows, seeds, start: str) -> None:
        """``_reset_robot`` for each of ``rows`` (seeds indexed by robot, or None), then the fleet-wide flags."""
        for i in rows:
            self._reset_robot(int(i), None if seeds is None else seeds[i], start)
        self._any_pushes = bool(self._push_probability.any())
        self._any_sensors = bool(self._counts.any() or self._uses_odometry.any())

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, REAL_TYPES) and not isinstance(seed, (bool, np.bool_)):
            seeds = [whole("seed", seed, 0) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)):
            if len(seed) != n:
                raise ValueError(f"seed as a list must have num_envs = {n} entries, got {len(seed)}")
            seeds = [None if s is None else whole(f"seed[{i}]", s, 0) for i, s in enumerate(seed)]
        else:
            raise TypeError(
                f"seed must be None, a whole number >= 0 (robot i gets seed + i) or a list of {n} of them (or None), "
                f"got {seed!r}"
            )
        super().reset(seed=seeds[0] if isinstance(seed, REAL_TYPES) else None)
        options = options_dict("options", options, VECTOR_RESET_OPTIONS)
        start = check_start(options.get("start", self.start), "options['start']")
        mask = options.get("reset_mask")
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a boolean array of shape ({n},) with a True entry")
            if not self._initialised[~mask].all():
                raise ValueError(
                    "options['reset_mask'] leaves robots that were never reset: the first reset must reset every "
                    f"robot, got mask {mask.tolist()}"
                )
        limits = self._episode_steps_option(options.get("episode_steps"))  # checked before any robot is reset
        self._reset_robots(np.flatnonzero(mask), seeds, start)
        if limits is not None:
            self._limits[mask] = limits[mask]
        obs, info, _ = self._observe(np.zeros(n), integrate=False)
        if not mask.all():
            info = {key: value for key, value in info.items()}
            for key in INFO_KEYS:
                info[f"_{key}"] = mask.copy()
        return obs, info

    def _episode_steps_option(self, value: Any) -> np.ndarray | None:
        if value is None:
            return None
        n, most = self.num_envs, self.max_episode_steps
        if not self.time_limited:
            raise ValueError("options['episode_steps'] needs a time limit: this env has max_episode_steps=-1")
        steps = np.asarray(value)
        if (isinstance(value, np.ma.MaskedArray) or steps.shape != (n,) or steps.dtype.kind not in "iuf"
                or not np.all(np.isfinite(steps)) or np.any(steps != np.round(steps))
                or np.any(steps < 1) or np.any(steps > most)):  # fmt: skip
            raise ValueError(f"options['episode_steps'] must be {n} whole numbers from 1 to max_episode_steps = "
                             f"{most}, one a robot, got {value!r}")  # fmt: skip
        return steps.astype(np.int64)

    # Step ----------------------------------------------------------------------------------------------
    def step(self, actions: Any):
        n = self.num_envs
        if not self._initialised.all():
            raise gym.error.ResetNeeded("call reset() before step(): the robots have no episode yet")
        refuse_masked("actions", actions)
        try:
            a = np.array(actions, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"actions must be a numeric array of shape ({n}, 2), got {actions!r}") from exc
        if a.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError("actions must be finite")
        np.clip(a, -1.0, 1.0, out=a)
        p = self.params
        restarting = self._autoreset.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else np.zeros(n, bool)
        active = ~restarting

        command = a * self._action_scale
        if len(self._history) > 1:
            self._history = np.roll(self._history, 1, axis=0)
            self._history[0] = command
            command = self._history[self._delay, self._rows]
        sp_right, sp_left = limit_wheel_setpoints(
            command[:, 0], command[:, 1], p.wheel_radius_m, p.wheel_separation_m, p.wheel_setpoint_limit_rad_per_s,
            ArrayOps,
        )
        setpoints = stack_columns(sp_right, sp_left)
        kp, ki, dt, supply = p.pi_kp_v_per_rev_s, p.pi_ki_v_per_rev, p.control_dt_s, p.supply_voltage_v
        # (29) on both wheels of every robot in one call: the loops are elementwise
        voltages, self._pi_integral = pi_step(
            setpoints, self._measured, self._pi_integral, kp, ki, dt, supply, ArrayOps
        )
        pushed = np.flatnonzero(self._push_probability > 0.0) if self._any_pushes else ()
        for i in pushed:  # the single env's draws, robot by robot
            rng = self._robot_rng(int(i), None)
            if active[i] and rng.random() < self._push_probability[i]:
                direction = rng.uniform(-math.pi, math.pi)
                magnitude = self._push_impulse[i]
                self.physics.apply_impulse(int(i), (magnitude * math.cos(direction), magnitude * math.sin(direction)))
        applied = voltages * self._supply_scale[:, None]
        self.physics.step(applied[:, 0], applied[:, 1])
        self._steps += 1
        self._setpoints = setpoints
        self._voltages = voltages
        r = p.wheel_radius_m
        self._command = stack_columns(
            r * (sp_right + sp_left) / 2.0, r * (sp_right - sp_left) / p.wheel_separation_m
        )  # (8)
        self._read_sensors(dt, active)
        change = a - self._last_action
        rate_cost = action_rate(change[:, 0], change[:, 1], ArrayOps)
        self._last_action = a
        if restarting.any():
            # NEXT_STEP: these robots start their new episode now (their action is ignored); reset them before the
            # observation so that one pass observes everyone: no integral, no action rate for the fresh ones
            self._reset_robots(np.flatnonzero(restarting), None, self.start)
            rate_cost[restarting] = 0.0
        obs, info, reward = self._observe(rate_cost, integrate=active)
        terminated = info["position_error"] > self.lost_distance_m
        truncated = self._steps >= self._limits if self.time_limited else np.zeros(self.num_envs, bool)
        if restarting.any():
            reward[restarting] = 0.0
            terminated[restarting] = truncated[restarting] = False
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._autoreset = done
        elif done.any():  # SAME_STEP
            final_obs = np.full(n, None, dtype=object)
            for i in np.flatnonzero(done):
                final_obs[i] = obs[i].copy()
            final_info = {key: info[key].copy() for key in INFO_KEYS}
            final_info.update({f"_{key}": done.copy() for key in INFO_KEYS})
            self._restart(np.flatnonzero(done), obs, info)
            info.update({"final_obs": final_obs, "_final_obs": done.copy(), "final_info": final_info,
                         "_final_info": done.copy()})  # fmt: skip
        return obs, reward, terminated, truncated, info

    def _restart(self, rows: np.ndarray, obs: np.ndarray, info: dict[str, Any]) -> None:
        """Autoreset the robots in ``rows`` (unseeded, like a single env's reset()) and write their first
        observations and infos into ``obs`` and ``info`` in place."""
        self._reset_robots(rows, None, self.start)
        fresh_obs, fresh_info, _ = self._observe(np.zeros(len(rows)), rows, integrate=False)
        obs[rows] = fresh_obs
        for key, value in fresh_info.items():
            if not key.startswith("_"):
                info[key][rows] = value

    def _read_sensors(self, dt: float, active: np.ndarray) -> None:
        """Encoders, gyro and odometry, as ``WMRTrackEnv._read_sensors`` on arrays."""
        physics = self.physics
        counts = self._counts
        if not self._any_sensors:
            self._measured = physics.wheel_speeds
            return
        angles = encoder_angle(physics.wheel_angles, counts[:, None], ArrayOps)
        increments = angles - self._encoder_angles
        self._encoder_angles = angles
        self._measured = np.where(counts[:, None] > 0, increments / dt, physics.wheel_speeds)
        if self._uses_odometry.any():
            heading = physics.pose()[:, 2]
            gyro = gyro_rate(heading, self._heading, dt, self._gyro_bias)
            for i in np.flatnonzero(self._uses_odometry & (self._gyro_noise > 0) & active):
                gyro[i] += self._gyro_noise[i] * float(self._robot_rng(int(i), None).standard_normal())
            self._heading = heading
            x, y, theta = self._odometry[:, 0], self._odometry[:, 1], self._odometry[:, 2]
            updated = stack_columns(*odometry_step(
                x, y, theta, increments[:, 0], increments[:, 1], gyro, dt, self.params.wheel_radius_m, ArrayOps
            ))  # fmt: skip
            self._odometry = np.where(self._uses_odometry[:, None], updated, self._odometry)

    def _reference_rows(self, rows: np.ndarray, steps: np.ndarray) -> np.ndarray:
        """The reference of ``rows`` at control steps ``steps``, (n, 5): from the tables, past their end from the
        reference itself (as the single env does)."""
        inside = np.minimum(steps, self.max_episode_steps)
        table = self._shared_table[inside] if self._shared_table is not None else self._tables[rows, inside]
        if np.any(steps > self.max_episode_steps):
            table = table.copy()
            for late in np.flatnonzero(steps > self.max_episode_steps):
                t = np.array([int(steps[late]) * self.params.control_dt_s])
                table[late] = self.episode_sources[rows[late]].reference.tabulate(t)[0]
        return table

    def _reference_ahead(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v_r, w_r) of ``rows`` reference_ahead_steps ahead."""
        table = self._reference_rows(rows, self._steps[rows] + self._ahead_steps)
        return table[:, 3], table[:, 4]

    def _reference_preview(self, rows: np.ndarray) -> list[np.ndarray]:
        """(v_r, w_r) of ``rows`` at each of reference_preview_steps' leads, flat."""
        tables = [self._reference_rows(rows, self._steps[rows] + lead) for lead in self._preview_steps]
        return [column for table in tables for column in (table[:, 3], table[:, 4])]

    def _observe(self, rate_cost: np.ndarray, rows: np.ndarray | None = None, integrate: Any = True):
        """Observations, infos and rewards of all robots, or only of ``rows`` (index array).

        ``integrate``: advance the error integrals (of the robots where it is True, if an array over ``rows``).
        """
        physics = self.physics
        pose, cos_theta, sin_theta = physics.pose(), physics.pose_cos, physics.pose_sin
        if rows is None:
            rows = self._rows
            fresh: Any = np.copy  # the whole arrays, copied: the info's arrays are never written later
        else:
            pose, cos_theta, sin_theta = pose[rows], cos_theta[rows], sin_theta[rows]

            def fresh(array: np.ndarray) -> np.ndarray:  # np.copy's place for some rows
                return array[rows]

        n = len(rows)
        ref = self._reference_rows(rows, self._steps[rows])  # past the table only without a time limit
        odometry = self._odometry[rows]
        uses_odometry = self._uses_odometry[rows]
        error = stack_columns(
            *error_in_robot_frame(pose[:, 0], pose[:, 1], pose[:, 2], cos_theta, sin_theta, *ref[:, :3].T)
        )  # (10)
        believed = (
            np.where(uses_odometry[:, None], error_state(odometry, ref[:, :3]), error) if uses_odometry.any() else error
        )
        distance = np.hypot(error[:, 0], error[:, 1])
        if not np.all(np.isfinite(distance)):
            bad = np.flatnonzero(~np.isfinite(distance))
            raise RuntimeError(f"the simulation produced a non-finite state for robots {bad.tolist()}")
        reward, position_cost, heading_cost = tracking_reward(
            distance, error[:, 2], rate_cost, self.reward_weights, ArrayOps
        )
        bound = POSITION_BOUND_LOST_DISTANCES * self.lost_distance_m  # the rest lies inside its bounds already
        position = np.minimum(np.maximum(believed[:, :2], -bound), bound)
        columns = [position[:, 0], position[:, 1], believed[:, 2], ref[:, 3], ref[:, 4]]
        if self.extra_observations:
            if np.any(integrate):
                dt = self.params.control_dt_s
                integral_x, integral_y = self._error_integral[rows].T
                updated = stack_columns(*integrate_error(integral_x, integral_y, position[:, 0], position[:, 1], dt,
                                                         ArrayOps))
                keep = np.asarray(integrate, dtype=bool)
                self._error_integral[rows] = np.where(keep[..., None], updated, self._error_integral[rows])
            inputs = FeatureInputs(columns, self._measured[rows].T, self._last_action[rows].T,
                                   self._error_integral[rows].T, self.params.max_wheel_speed_rad_per_s,
                                   self._reference_ahead(rows) if self._ahead_steps else None,
                                   self._reference_preview(rows) if self._preview_steps else None)  # fmt: skip
            columns += extra_feature_values(self.extra_observations, inputs, ArrayOps)
        obs = np.empty((n, len(columns)), dtype=np.float32)
        for j, column in enumerate(columns):
            obs[:, j] = column
        info = {
            "pose": pose,
            "reference_pose": ref[:, :3].copy(),
            "error": error,
            "position_error": distance,
            "command": fresh(self._command),
            "wheel_setpoints": fresh(self._setpoints),
            "wheel_speeds": fresh(physics.wheel_speeds),
            "voltages": fresh(self._voltages),
            "lateral_slip": fresh(physics.lateral_slip_m_per_s),
            "in_domain": domain_15(error[:, 0], error[:, 1], ref[:, 3], DOMAIN_C1, ArrayOps),  # (15)
            "time": self._steps[rows] * self.params.control_dt_s,
            "reward_position": position_cost,
            "reward_heading": heading_cost,
            "reward_action_rate": np.asarray(rate_cost, dtype=np.float64).copy(),
        }  # the keys of wmr_gym.envs.observation.INFO_KEYS, in its order
        everyone = np.ones(n, dtype=bool)
        info.update(dict.fromkeys(MASK_KEYS, everyone))
        if self._uses_odometry.any():
            info["pose_estimate"] = odometry
            info["error_estimate"] = believed
            info["_pose_estimate"] = info["_error_estimate"] = uses_odometry
        return obs, info, reward

    # Reference preview -------------------------------------------------------------------------------------
    @property
    def elapsed_steps(self) -> np.ndarray:
        """Control periods since each robot's last reset, shape (num_envs,)."""
        return self._steps.copy()

    def reference_preview(self, num_samples: int, stride: int = 1) -> np.ndarray:
        """``WMRTrackEnv.reference_preview`` of every robot: shape (num_envs, num_samples, 5)."""
        dt = self.params.control_dt_s
        return np.stack([
            preview_rows(self._shared_table if self._shared_table is not None else self._tables[i],
                         self.episode_sources[i].reference, int(self._steps[i]), num_samples, stride, dt)
            for i in range(self.num_envs)
        ])  # fmt: skip

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the robots share one pymunk Space and draw no window."""
