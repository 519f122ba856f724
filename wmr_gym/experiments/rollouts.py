"""Running episodes and recording them: in a WMRTrack env, and on the ideal kinematic model (7)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers.base import TrackingController
from wmr_gym.envs.observation import INFO_NAMES, ODOMETRY_INFO_NAMES
from wmr_gym.envs.splits import TEST_SEED, VALIDATION_ENV_ID, VALIDATION_EPISODES, VALIDATION_SEED  # noqa: F401
from wmr_gym.model.checks import check_predict, predicted_action, whole
from wmr_gym.model.kinematics import error_state, integrate_unicycle, pose_from_error
from wmr_gym.model.references import Reference
from wmr_gym.registration import EPISODE_STEPS_LIMIT, MAX_EPISODE_STEPS, check_env_id


@dataclass
class EpisodeRecord:
    """Time series of one episode. Sample 0 is the reset state; arrays have N+1 rows for N steps.

    Fields (units): time (s), pose and reference_pose (m, m, rad), error (x_e, y_e, theta_e), position_error (m),
    command (applied v in m/s, w in rad/s), wheel_setpoints and wheel_speeds (right, left; rad/s), voltages
    (right, left; V), lateral_slip (m/s), in_domain, reward (NaN at sample 0), measured_velocity (v, w of the
    chassis, m/s and rad/s), dt (s), supply_voltage_v (V); ``extra`` holds pose_estimate and error_estimate
    when the robot navigates by odometry.
    """

    time: np.ndarray
    pose: np.ndarray
    reference_pose: np.ndarray
    error: np.ndarray
    position_error: np.ndarray
    command: np.ndarray
    wheel_setpoints: np.ndarray
    wheel_speeds: np.ndarray
    voltages: np.ndarray
    lateral_slip: np.ndarray
    in_domain: np.ndarray
    reward: np.ndarray
    measured_velocity: np.ndarray
    dt: float
    supply_voltage_v: float
    terminated: bool = False
    extra: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.time)


# the info keys an EpisodeRecord keeps as its fields (the reward's costs are left out), and the optional ones
RECORDED_INFO = tuple(key for key in INFO_NAMES if key in EpisodeRecord.__dataclass_fields__)
OPTIONAL_INFO = ODOMETRY_INFO_NAMES  # with pose_source="odometry"


def supervisor_of(policy: Any) -> bool:
    """Whether ``policy`` is a ``wmr_gym.rl.supervisor.Supervised``: its records then keep ``extra["fallback_active"]``
    (whether the fallback drove each control period; False at sample 0)."""
    return hasattr(policy, "monitor_step") and hasattr(policy, "active")


def run_episode(
    env: Any,
    policy: Any,
    seed: int | None = None,
    options: dict | None = None,
    max_steps: int | None = None,
    deterministic: bool = True,
) -> EpisodeRecord:
    """Run ``policy`` (anything with SB3's ``predict``) in a WMRTrack env until it ends; record every step.

    A policy with ``bind(env)`` (those of ``wmr_gym.rl.policies``) is bound to ``env`` first; ``max_steps`` (at
    most ``EPISODE_STEPS_LIMIT``: every step is recorded) cuts the episode short."""
    if max_steps is not None:
        max_steps = whole("max_steps", max_steps, 0, EPISODE_STEPS_LIMIT)
    if hasattr(policy, "bind"):
        policy.bind(env)
    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    rows = [info]
    rewards = [np.nan]
    velocities = [base.physics.body_velocity()]
    terminated = truncated = False
    steps = 0
    supervised = supervisor_of(policy)
    fallback_active = [False]
    while not (terminated or truncated) and (max_steps is None or steps < max_steps):
        action = predicted_action(policy.predict(obs, deterministic=deterministic))
        if supervised:
            fallback_active.append(bool(policy.active[0]))
        obs, reward, terminated, truncated, info = env.step(action)
        rows.append(info)
        rewards.append(reward)
        velocities.append(base.physics.body_velocity())
        steps += 1
    arrays = {key: np.array([row[key] for row in rows]) for key in RECORDED_INFO}
    extra = {key: np.array([row[key] for row in rows]) for key in OPTIONAL_INFO if key in rows[0]}
    if supervised:
        extra["fallback_active"] = np.array(fallback_active)
    vel = np.array(velocities)
    return EpisodeRecord(
        reward=np.array(rewards),
        measured_velocity=vel[:, [0, 2]],
        dt=base.params.control_dt_s,
        supply_voltage_v=base.params.supply_voltage_v,
        terminated=bool(terminated),
        extra=extra,
        **arrays,
    )


def simulate_ideal(
    controller: TrackingController,
    reference: Reference,
    initial_error: tuple[float, float, float],
    seconds: float,
    dt_s: float = 0.01,
) -> EpisodeRecord:
    """The paper's simulation without motors: (7) with perfect actuators, the command applied exactly and held
    over each control period (integrated as an exact arc), no limits."""
    n = int(round(seconds / dt_s))
    ref = reference.tabulate(np.arange(n + 1) * dt_s)
    poses = np.empty((n + 1, 3))
    poses[0] = pose_from_error(ref[0, :3], initial_error)
    commands = np.zeros((n + 1, 2))
    for k in range(n):
        e = error_state(poses[k], ref[k, :3])
        commands[k + 1] = controller.command(e, ref[k, 3], ref[k, 4])
        poses[k + 1] = integrate_unicycle(poses[k], commands[k + 1], dt_s)
    errors = error_state(poses, ref[:, :3])
    in_domain = getattr(controller, "in_domain", None)
    return EpisodeRecord(
        time=np.arange(n + 1) * dt_s,
        pose=poses,
        reference_pose=ref[:, :3],
        error=errors,
        position_error=np.hypot(errors[:, 0], errors[:, 1]),
        command=commands,
        wheel_setpoints=np.zeros((n + 1, 2)),
        wheel_speeds=np.zeros((n + 1, 2)),
        voltages=np.zeros((n + 1, 2)),
        lateral_slip=np.zeros(n + 1),
        in_domain=in_domain(errors, ref[:, 3]) if in_domain else np.ones(n + 1, dtype=bool),
        reward=np.full(n + 1, np.nan),
        measured_velocity=commands.copy(),
        dt=dt_s,
        supply_voltage_v=np.inf,
    )


def run_vector_episodes(
    env_id: str,
    policy: Any,
    seed: int,
    num_episodes: int,
    start: str = "random",
    max_steps: int = MAX_EPISODE_STEPS,
    **env_kwargs: Any,
) -> list[EpisodeRecord]:
    """``num_episodes`` seed-matched episodes at once in the native vector env: robot i has seed ``seed + i``,
    as ``gym.make(env_id).reset(seed=seed + i)``. Each robot's record stops when its episode ends."""
    import gymnasium as gym

    venv = gym.make_vec(env_id, num_envs=num_episodes, max_episode_steps=max_steps, **env_kwargs)
    if hasattr(policy, "bind"):
        policy.bind(venv)
    obs, info = venv.reset(seed=seed, options={"start": start})
    keys = RECORDED_INFO
    history = {key: [info[key].copy()] for key in keys}
    rewards = [np.full(num_episodes, np.nan)]
    alive = np.ones(num_episodes, dtype=bool)
    length = np.full(num_episodes, max_steps + 1)
    terminated_any = np.zeros(num_episodes, dtype=bool)
    supervised = supervisor_of(policy)
    fallback_active = [np.zeros(num_episodes, dtype=bool)]
    for step in range(max_steps):
        actions = predicted_action(policy.predict(obs, deterministic=True))
        if supervised:
            fallback_active.append(policy.active.copy())
        obs, reward, terminated, truncated, info = venv.step(actions)
        for key in keys:
            history[key].append(info[key].copy())
        rewards.append(reward.copy())
        ended = alive & (terminated | truncated)
        length[ended] = step + 2
        terminated_any |= alive & terminated
        alive &= ~ended
        if not alive.any():
            break
    venv.close()
    stacked = {key: np.stack(values) for key, values in history.items()}
    reward_array = np.stack(rewards)
    params = venv.unwrapped.params  # type: ignore[attr-defined]  # a WMRTrack vector env
    records = []
    for i in range(num_episodes):
        n = min(length[i], len(reward_array))
        records.append(
            EpisodeRecord(
                **{key: stacked[key][:n, i] for key in keys},
                reward=reward_array[:n, i],
                measured_velocity=np.full((n, 2), np.nan),
                dt=params.control_dt_s,
                supply_voltage_v=params.supply_voltage_v,
                terminated=bool(terminated_any[i]),
                extra={"fallback_active": np.stack(fallback_active)[:n, i]} if supervised else {},
            )
        )
    return records


def seed_spread(results: list[dict], metric: str = "rms_position_error_m") -> dict[str, Any]:
    """The spread over training seeds of ``metric`` in ``evaluate``'s rows of an agent: each seed's mean over its
    episodes, and their mean, standard deviation, minimum and maximum."""
    seeds = sorted({row["training_seed"] for row in results if "training_seed" in row})
    if not seeds:
        raise ValueError("results must be evaluate()'s rows of an agent (with training_seed), got none")
    missing = sorted({str(row.get("training_seed")) for row in results if metric not in row})
    if missing:
        numeric = sorted(k for k, v in results[0].items() if isinstance(v, (int, float)) and not isinstance(v, bool))
        raise ValueError(f"metric {metric!r} is not in the rows (training seeds {', '.join(missing)}); the rows hold "
                         f"{numeric}")  # fmt: skip
    means = {s: float(np.mean([row[metric] for row in results if row.get("training_seed") == s])) for s in seeds}
    values = np.array(list(means.values()))
    return {"metric": metric, "per_seed": means, "mean": float(values.mean()), "std": float(values.std()),
            "min": float(values.min()), "max": float(values.max())}  # fmt: skip


def _checked_seeds(seeds: Any) -> list[int]:
    """``evaluate``'s seeds as whole numbers >= 0, at least one; a ValueError naming what is wrong otherwise."""
    if isinstance(seeds, (str, bytes)) or not (isinstance(seeds, Sequence) or np.ndim(seeds) == 1):
        raise ValueError(f"seeds must be a sequence of whole numbers >= 0 (a list, tuple, range or 1-D array), "
                         f"got {seeds!r}")
    seed_values = [whole(f"seeds[{k}]", seed, 0) for k, seed in enumerate(seeds)]
    if not seed_values:
        raise ValueError("seeds must hold at least one seed (an evaluation of no episode has no result), got []")
    return seed_values


def evaluate(
    policy: Any,
    env_id: str = "WMRTrack-v0",
    seeds: Any = (0,),
    start: str = "random",
    max_steps: int | None = None,
    **env_kwargs: Any,
) -> list[dict]:
    """Evaluate any policy on any registered id: one episode per seed, the metrics of each.

    ``policy`` is a name (``"smc"``, ``"kanayama"``, ``"mpc"``), a run folder of agents/train.py, a policy of
    ``wmr_gym.rl.policies`` or any object with SB3's ``predict``. A shipped agent by name
    (``"residual_ppo_tuned_frames"``) or an agent folder of seed_<k>/ runs is evaluated at every training seed: each
    row then also holds its ``training_seed``, and ``seed_spread(results)`` gives the spread of a metric over the
    seeds. The env is made to fit it: the observation features
    a trained agent needs (its ``env_kwargs``) are added, and the policy is bound to the env (its robot's limits,
    the MPC's preview). Each dict holds the seed, whether the robot was lost, and ``wmr_gym.experiments.metrics.
    tracking_metrics`` of the episode (``rms_position_error_m``, ``mean_position_error_last_5s_m``, ...)::

        from wmr_gym.experiments.rollouts import evaluate
        results = evaluate("ppo", "WMRTrackFigure8-v0", seeds=range(5), start="paper")  # every training seed

    ``max_steps`` (None: the env's 20 s) is at most 1,000,000 control periods, as the vector env's episodes: every
    step is recorded.
    """
    import gymnasium as gym

    from wmr_gym.experiments.metrics import tracking_metrics
    from wmr_gym.rl.policies import agent_folder, agent_seeds, load_policy

    if isinstance(policy, (str, Path)):
        folder = agent_folder(policy) if isinstance(policy, str) and not Path(policy).exists() else Path(policy)
        if folder is not None and not (folder / "manifest.json").exists() and agent_seeds(folder):  # an agent
            return [{"training_seed": training_seed, **row} for training_seed in agent_seeds(folder)
                    for row in evaluate(load_policy(folder, seed=training_seed), env_id, seeds, start, max_steps,
                                        **env_kwargs)]  # fmt: skip
        policy = load_policy(policy)
    check_predict("policy", policy)
    check_env_id(env_id)
    seed_values = _checked_seeds(seeds)
    kwargs = {**dict(getattr(policy, "env_kwargs", None) or {}), **env_kwargs}
    if max_steps is not None:
        # every step is recorded: the vector env's limit on an episode bounds the memory (1e9 steps ran for days)
        kwargs["max_episode_steps"] = whole("max_steps", max_steps, 1, EPISODE_STEPS_LIMIT)
    env = gym.make(env_id, **kwargs)
    results = []
    for seed in seed_values:
        record = run_episode(env, policy, seed=seed, options={"start": start})
        results.append({"seed": seed, "terminated": record.terminated, **tracking_metrics(record)})
    env.close()
    return results
