"""The optimum of an episode: the best any controller can do on it, solved as one optimal-control problem.

    from wmr_gym.experiments.optimal import solve_episode
    result = solve_episode("WMRTrack-v0", seed=0, options={"start": "paper"})
    result.relaxation.rms_m        # voltages free within the supply: a lower bound for every controller
    result.setpoints.rms_m         # set-points through the PI loops (29): a plan in the env's own action space
    result.setpoints_replayed_rms_m  # that plan's actions replayed open loop in the env itself

The reference is known in full (an oracle may know it) and the robot is the episode's own (the nominal one, or a
randomised robot's sampled parameters). Two problems, both over every control period of the episode, solved by
CasADi's Opti with IPOPT (multiple shooting: every period's state is a variable, so the KKT system is banded):

- **The relaxation.** The wheel voltages are free within +-supply (the PI loops are dropped): no controller of this
  plant can track closer, since every controller's voltages are such a sequence.
- **The set-point plan.** The wheel set-points are the decisions, within the limiter's +-setpoint limit (every such
  pair is one action of the env: the limiter keeps it whole), and the voltages are what the PI loops (29) make of
  them. The restriction chosen: the PI output may not saturate (|u| <= supply), so the anti-windup clamp never acts
  and the loop is the linear law exactly; a plan that meets it is carried out by the env as planned, so the bound is
  achievable, and it is a lower bound only for the controllers that do not saturate the PI loops.

The wheel chain is the env's own step: ``wheel_map`` derives the 2x2 matrices A, B of ``w+ = A w + B u`` from the
physics layer's traction kernel (the DC motor (28) held over the period, exactly, loaded by the chassis' mass and
inertia through the rolling constraint), valid while the traction stays within its friction limits. The pose is
integrated with the new speeds at the midpoint heading; ``model_rollout`` and the replay measure what that costs.

The cost is the score's: the sum over periods 1..N of the squared position error; a small weight on the change of
the decisions (``smoothing``, default 1e-6 in V^2 or (rad/s)^2 per m^2) keeps the problem well posed where the
position does not depend on them. The first solve starts from the tuned Kanayama law's own episode in the env.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from wmr_gym.model.params import TWO_PI
from wmr_gym.physics.robot import traction_kernel


@dataclass(frozen=True)
class EpisodeProblem:
    """What an oracle knows of an episode (SI units; wheels in (right, left) order).

    Attributes:
        env_id, seed, options, env_kwargs: the episode: ``gym.make(env_id, **env_kwargs).reset(seed=seed,
            options=options)``.
        reference: (N + 1, 2) reference positions x_r, y_r at the control instants 0..N.
        pose0: the robot's pose (x, y, theta) at reset, of the axle midpoint.
        wheels0: the wheel speeds at reset (rad/s).
        a, b: the wheel map ``w+ = a w + b u`` over one control period (2x2 each; u in V).
        radius_m, separation_m: the wheels' radii (right, left) and the track.
        supply_v, setpoint_limit_rad_per_s: the voltage and set-point bounds.
        kp, ki, dt_s: the PI loops' gains (V per rev/s, V per rev) and the control period.
        max_linear_m_per_s, max_angular_rad_per_s: the action's scale (action = command / max).
    """

    env_id: str
    seed: int
    options: dict | None
    env_kwargs: dict
    reference: np.ndarray
    pose0: tuple[float, float, float]
    wheels0: tuple[float, float]
    a: np.ndarray
    b: np.ndarray
    radius_m: tuple[float, float]
    separation_m: float
    supply_v: float
    setpoint_limit_rad_per_s: float
    kp: float
    ki: float
    dt_s: float
    max_linear_m_per_s: float
    max_angular_rad_per_s: float

    @property
    def steps(self) -> int:
        return len(self.reference) - 1


@dataclass(frozen=True)
class Plan:
    """A solved problem: its decisions (N, 2), the model's wheel speeds (N + 1, 2) and poses (N + 1, 3), the
    model's RMS position error over periods 1..N (m), IPOPT's status and the solve's wall time (s)."""

    decisions: np.ndarray
    wheels: np.ndarray
    poses: np.ndarray
    rms_m: float
    status: str
    solve_s: float


@dataclass(frozen=True)
class EpisodeOptimum:
    """The oracle's answer for one episode: both plans, and the set-point plan replayed in the env open loop and
    tracked by the tuned Kanayama law (``replay_tracking``)."""

    problem: EpisodeProblem
    relaxation: Plan
    setpoints: Plan
    setpoints_replayed_rms_m: float
    setpoints_tracked_rms_m: float


def wheel_map(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the env's wheel step ``w+ = A w + B u`` for one robot's ``TractionModel`` whose period is one
    substep, read off its traction kernel by superposition: the chassis' speeds before the step are those the
    rolling constraint gives the wheels (r_i w_i = v + omega arm_i), and the kernel is linear while the traction
    stays within its friction limits."""
    step = traction_kernel(model)
    radius = np.array([model.radius_right_m, model.radius_left_m])
    arms = np.array([[1.0, model.arm_right_m], [1.0, model.arm_left_m]])

    def next_wheels(w: np.ndarray, u: np.ndarray) -> np.ndarray:
        forward, angular = np.linalg.solve(arms, radius * w)
        right, left, *_ = step(float(w[0]), float(w[1]), float(u[0]), float(u[1]), float(forward), float(angular))
        return np.array([right, left])

    zero = np.zeros(2)
    a = np.column_stack([next_wheels(np.eye(2)[i], zero) for i in range(2)])
    b = np.column_stack([next_wheels(zero, np.eye(2)[i]) for i in range(2)])
    return a, b


def has_bound(env: Any) -> bool:
    """Whether the episode an env was just reset to has an oracle's bound: no random pushes, ideal sensors (the PI
    loops see the true wheel speeds) and no actuation delay. The sampled robot (motors, geometry, payload, friction,
    supply sag) an oracle may know; the randomized and hardware presets draw pushes, encoders and noise too."""
    base = env.unwrapped
    return not base._push_probability and base._ideal_sensors and not base.disturbances.actuation_delay_steps


def episode_problem(env_id: str = "WMRTrack-v0", seed: int = 0, options: dict | None = None,
                    require_bound: bool = True, nominal_model: bool = False,
                    **env_kwargs: Any) -> EpisodeProblem:  # fmt: skip
    """The oracle's view of the episode ``env_id`` reset with ``seed`` and ``options``: its reference in full, its
    robot's own wheel map and bounds. A ValueError for a preset whose disturbances cannot be known in advance,
    unless ``require_bound`` is False (a teacher plans on the episode's robot all the same, and its feedback law
    meets the pushes and the sensors' noise as they come). ``nominal_model``: plan on the nominal robot (the env's
    RobotParams, no sampled deviation), as a controller that is not told the episode's robot must."""
    env = gym.make(env_id, **env_kwargs)
    base: Any = env.unwrapped
    env.reset(seed=seed, options=options)
    if require_bound and not has_bound(env):
        env.close()
        raise ValueError(f"{env_id} (seed {seed}) has no bound: its pushes, sensor noise or actuation delay cannot be "
                         "known in advance")  # fmt: skip
    physics, p = base.physics, base.params
    if physics.model.dt_s != p.control_dt_s:
        raise ValueError(f"the oracle needs one physics substep a control period, got {p.n_substeps}")
    steps = int(env.spec.max_episode_steps) if env.spec and env.spec.max_episode_steps else 0
    if steps < 1:
        raise ValueError(f"the oracle needs an episode of a known length: {env_id} has no max_episode_steps")
    reference = base.reference_preview(steps + 1)[:, :2].astype(np.float64)
    if nominal_model:
        from wmr_gym.physics.robot import Plant, TractionModel

        plant = Plant.build(p)
        a, b = wheel_map(TractionModel.from_plant(plant))
    else:
        plant = physics.plant
        a, b = wheel_map(physics.model)
        b = b * base.disturbances.supply_voltage_scale  # a sagging battery delivers this share of what the PI asks
    env.close()
    return EpisodeProblem(
        env_id=env_id,
        seed=seed,
        options=options,
        env_kwargs=dict(env_kwargs),
        reference=reference,
        pose0=tuple(physics.pose()),
        wheels0=tuple(physics.wheel_speeds),
        a=a,
        b=b,
        radius_m=(float(plant.wheel_radius_m[0]), float(plant.wheel_radius_m[1])),
        separation_m=float(plant.wheel_separation_m),
        supply_v=p.supply_voltage_v,
        setpoint_limit_rad_per_s=p.wheel_setpoint_limit_rad_per_s,
        kp=p.pi_kp_v_per_rev_s,
        ki=p.pi_ki_v_per_rev,
        dt_s=p.control_dt_s,
        max_linear_m_per_s=base.max_linear_speed_m_per_s,
        max_angular_rad_per_s=base.max_angular_speed_rad_per_s,
    )


def _body_speeds(problem: EpisodeProblem, right: Any, left: Any) -> tuple[Any, Any]:
    """(v, omega) of the axle midpoint from the wheel speeds (rad/s), by (8) with each wheel's own radius."""
    right, left = problem.radius_m[0] * right, problem.radius_m[1] * left
    return (right + left) / 2.0, (right - left) / problem.separation_m


def _pose_step(problem: EpisodeProblem, x: Any, y: Any, theta: Any, v: Any, omega: Any, cos: Any, sin: Any) -> list:
    """The pose (x, y, theta) one period on, moved with the new speeds at the midpoint heading."""
    h = problem.dt_s
    heading = theta + 0.5 * h * omega
    return [x + h * v * cos(heading), y + h * v * sin(heading), theta + h * omega]


def model_rollout(problem: EpisodeProblem, voltages: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(wheel speeds (N + 1, 2), poses (N + 1, 3)) of the oracle's model under ``voltages`` (N, 2)."""
    n = len(voltages)
    wheels, poses = np.zeros((n + 1, 2)), np.zeros((n + 1, 3))
    wheels[0], poses[0] = problem.wheels0, problem.pose0
    for k in range(n):
        wheels[k + 1] = problem.a @ wheels[k] + problem.b @ voltages[k]
        v, omega = _body_speeds(problem, *wheels[k + 1])
        x, y, theta = poses[k]
        poses[k + 1] = _pose_step(problem, x, y, theta, v, omega, math.cos, math.sin)
    return wheels, poses


def _rms(problem: EpisodeProblem, poses: np.ndarray) -> float:
    d = np.hypot(*(poses[1:, :2] - problem.reference[1 : len(poses)]).T)
    return float(np.sqrt(np.mean(d**2)))


def _solve(problem: EpisodeProblem, setpoints: bool, guess: Guess, smoothing: float, max_iter: int) -> Plan:
    """One problem (the set-point plan if ``setpoints``, else the relaxation), from ``guess`` = (decisions (N, 2),
    wheels (N + 1, 2), poses (N + 1, 3))."""
    from wmr_gym.controllers.mpc import _casadi

    ca = _casadi("the oracle")
    n = problem.steps
    opti = ca.Opti()
    decisions, wheels, poses = opti.variable(2, n), opti.variable(2, n + 1), opti.variable(3, n + 1)
    a, b = ca.DM(problem.a), ca.DM(problem.b)
    opti.subject_to(wheels[:, 0] == ca.DM(problem.wheels0))
    opti.subject_to(poses[:, 0] == ca.DM(problem.pose0))
    if setpoints:  # (29) unsaturated: u = Kp e + Ki (I + e dt), I+ = I + e dt, e in rev/s
        integral = opti.variable(2, n + 1)
        opti.subject_to(integral[:, 0] == 0)
        error = (decisions - wheels[:, :n]) / TWO_PI
        integral_next = integral[:, :n] + error * problem.dt_s
        opti.subject_to(integral[:, 1:] == integral_next)
        voltages = problem.kp * error + problem.ki * integral_next
        limit = problem.setpoint_limit_rad_per_s
        opti.subject_to(opti.bounded(-limit, ca.vec(decisions), limit))
        opti.subject_to(opti.bounded(-problem.supply_v, ca.vec(voltages), problem.supply_v))
    else:
        voltages = decisions
        opti.subject_to(opti.bounded(-problem.supply_v, ca.vec(decisions), problem.supply_v))
    opti.subject_to(wheels[:, 1:] == ca.mtimes(a, wheels[:, :n]) + ca.mtimes(b, voltages))
    v, omega = _body_speeds(problem, wheels[0, 1:], wheels[1, 1:])
    before = (poses[0, :n], poses[1, :n], poses[2, :n])  # rows: an MX's [i] would be its i-th element
    opti.subject_to(poses[:, 1:] == ca.vertcat(*_pose_step(problem, *before, v, omega, ca.cos, ca.sin)))
    reference = ca.DM(problem.reference[1:].T)
    cost = ca.sumsqr(poses[:2, 1:] - reference) + smoothing * ca.sumsqr(decisions[:, 1:] - decisions[:, :-1])
    opti.minimize(cost)
    opti.set_initial(decisions, guess[0].T)
    opti.set_initial(wheels, guess[1].T)
    opti.set_initial(poses, guess[2].T)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": max_iter, "tol": 1e-8,
                                                  "sb": "yes", "linear_solver": "mumps"})  # fmt: skip
    start = time.perf_counter()
    try:
        solution = opti.solve()
        status = "solved"
    except RuntimeError:  # not converged within max_iter: keep the last iterate, say so
        solution = opti.debug
        status = str(opti.stats().get("return_status", "failed"))
    wall = time.perf_counter() - start
    plan_decisions = np.array(solution.value(decisions)).T.reshape(n, 2)
    plan_wheels = np.array(solution.value(wheels)).T.reshape(n + 1, 2)
    plan_poses = np.array(solution.value(poses)).T.reshape(n + 1, 3)
    return Plan(plan_decisions, plan_wheels, plan_poses, _rms(problem, plan_poses), status, wall)


Guess = tuple[np.ndarray, np.ndarray, np.ndarray]  # a solve's start: decisions (N, 2), wheels (N + 1, 2), poses


def warm_start(problem: EpisodeProblem, controller: str = "kanayama_tuned") -> dict[str, Guess]:
    """The episode run in the env by ``controller``, as the first guess of both problems: {"plan": its
    set-points, "relaxation": its voltages (as the PI loops asked for them)}, each with its wheel speeds and
    poses."""
    from wmr_gym.experiments.rollouts import run_episode
    from wmr_gym.rl.policies import load_policy

    env = gym.make(problem.env_id, **problem.env_kwargs)
    record = run_episode(env, load_policy(controller, env=env), seed=problem.seed, options=problem.options)
    env.close()
    n = problem.steps
    wheels, poses = record.wheel_speeds[: n + 1], record.pose[: n + 1]
    return {"plan": (record.wheel_setpoints[1 : n + 1], wheels, poses),
            "relaxation": (record.voltages[1 : n + 1], wheels, poses)}  # fmt: skip


def _drive(problem: EpisodeProblem, command: Any, action_dtype: type = np.float64) -> list[float]:
    """The episode run in the env with ``command(k, pose, r, separation) -> (v, w)`` (m/s, rad/s) as its actions
    (normalised, in ``action_dtype``); the position error after each step, until it ends. ``r`` and ``separation``
    are the geometry the env's limiter reads (the nominal one)."""
    env = gym.make(problem.env_id, **problem.env_kwargs)
    env.reset(seed=problem.seed, options=problem.options)
    base: Any = env.unwrapped
    r, separation = base.params.wheel_radius_m, base.params.wheel_separation_m
    pose = np.array(base.physics.pose())
    errors = []
    for k in range(len(problem.reference) - 1):
        v, w = command(k, pose, r, separation)
        action = np.array([v / problem.max_linear_m_per_s, w / problem.max_angular_rad_per_s])
        _, _, terminated, truncated, info = env.step(np.clip(action, -1.0, 1.0).astype(action_dtype))
        pose = np.asarray(info["pose"], dtype=np.float64)
        errors.append(info["position_error"])
        if terminated or truncated:
            break
    env.close()
    return errors


def _rms_of(errors: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(errors))))


def _body_command(setpoints: np.ndarray, r: float, separation: float) -> tuple[float, float]:
    """(v, w) that the limiter turns into the wheel set-points (right, left) by (8): within its bound, whole."""
    right, left = setpoints
    return r * (right + left) / 2.0, r * (right - left) / separation


def replay(problem: EpisodeProblem, setpoints: np.ndarray) -> float:
    """The RMS position error (m) of the env run open loop with the actions that give ``setpoints`` (N, 2): the
    limiter keeps every pair within its bound whole, so each is one action."""
    return _rms_of(_drive(problem, lambda k, pose, r, separation: _body_command(setpoints[k], r, separation)))


def replay_tracking(problem: EpisodeProblem, plan: Plan, controller: str = "kanayama_tuned",
                    last_window_s: float | None = None) -> Any:  # fmt: skip
    """The RMS position error (m) of the env run with a feedback law around a set-point plan: ``controller`` (the
    tuned Kanayama law) tracks the plan's own poses, fed the plan's commanded body velocities as its reference
    velocities, so that a deviation from the plan (the model's error, a disturbance) is corrected rather than kept.
    A slow, privileged teacher: it needs the episode's plan, one solve. With ``last_window_s``, (RMS, the mean
    error over the episode's last ``last_window_s`` seconds, whether it was lost)."""
    from wmr_gym.controllers.registry import controller_entry
    from wmr_gym.model.kinematics import error_state

    law = controller_entry(controller).build().with_limits(problem.max_linear_m_per_s, problem.max_angular_rad_per_s)

    def command(k: int, pose: np.ndarray, r: float, separation: float) -> Any:
        v_r, w_r = _body_command(plan.decisions[k], r, separation)
        return law.command(error_state(pose, plan.poses[k]), v_r, w_r)

    errors = _drive(problem, command, np.float32)  # the action space's dtype, as a policy gives it
    if last_window_s is None:
        return _rms_of(errors)
    window = max(1, int(round(last_window_s / problem.dt_s)))
    return _rms_of(errors), float(np.mean(errors[-window:])), bool(len(errors) < problem.steps)


def _episode_steps(max_seconds: float) -> int:
    """The control periods of an episode of ``max_seconds``."""
    from wmr_gym.model.params import RobotParams

    return int(round(max_seconds / RobotParams().control_dt_s))


def teacher_episode(env_id: str, seed: int, options: dict | None, max_seconds: float, smoothing: float = 1e-6,
                    max_iter: int = 500, nominal_model: bool = False, **env_kwargs: Any) -> dict[str, Any]:  # fmt: skip
    """The privileged teacher on one episode of any preset: the set-point plan on the episode's robot (or, with
    ``nominal_model``, on the nominal one) and full reference (from the tuned Kanayama law's episode), tracked in
    the env by that law (``replay_tracking``): its RMS, its mean error over the last 5 s, whether it was lost, and
    the solve's wall time."""
    env_kwargs["max_episode_steps"] = _episode_steps(max_seconds)
    problem = episode_problem(env_id, seed, options, require_bound=False, nominal_model=nominal_model, **env_kwargs)
    plan = _solve(problem, True, warm_start(problem)["plan"], smoothing, max_iter)
    rms, last_5s, lost = replay_tracking(problem, plan, last_window_s=5.0)
    return {"rms_position_error_m": rms, "mean_position_error_last_5s_m": last_5s, "terminated": lost,
            "status": plan.status, "solve_s": plan.solve_s}  # fmt: skip


WARM_STARTS = ("kanayama_tuned", "mpc")  # the controllers whose episodes start the solves


def solve_episode(env_id: str = "WMRTrack-v0", seed: int = 0, options: dict | None = None,
                  max_seconds: float | None = None, smoothing: float = 1e-6, max_iter: int = 500,
                  warm_starts: tuple[str, ...] = WARM_STARTS, **env_kwargs: Any) -> EpisodeOptimum:  # fmt: skip
    """Both optimal-control problems of an episode (``max_seconds`` shortens it), and the set-point plan replayed
    in the env. The problems are not convex (the position is a nonlinear function of the voltages), so each is
    solved from several starts and the best local optimum is kept: the episodes of ``warm_starts`` (their
    set-points for the plan, their voltages for the relaxation) and, for the relaxation, the plan's own solution,
    which is feasible for it; so the relaxation is never above the plan, nor (to the model's accuracy) above the
    controllers it started from. See the module's docstring."""
    if max_seconds is not None:
        env_kwargs["max_episode_steps"] = _episode_steps(max_seconds)
    problem = episode_problem(env_id, seed, options, **env_kwargs)
    guesses = [warm_start(problem, controller) for controller in warm_starts]
    plans = [_solve(problem, True, guess["plan"], smoothing, max_iter) for guess in guesses]
    plan = _best(plans)
    starts = [guess["relaxation"] for guess in guesses] + [(_plan_voltages(problem, plan), plan.wheels, plan.poses)]
    relaxation = _best([_solve(problem, False, start, smoothing, max_iter) for start in starts])
    return EpisodeOptimum(problem, relaxation, plan, replay(problem, plan.decisions), replay_tracking(problem, plan))


def _best(solved: list[Plan]) -> Plan:
    """The solved plan of the lowest RMS, its ``solve_s`` the wall time of all the starts' solves."""
    best = min(solved, key=lambda p: p.rms_m if p.status == "solved" else math.inf)
    return dataclasses.replace(best, solve_s=sum(p.solve_s for p in solved))


def _plan_voltages(problem: EpisodeProblem, plan: Plan) -> np.ndarray:
    """The voltages the PI loops (29), unsaturated, make of a set-point plan: (N, 2)."""
    error = (plan.decisions - plan.wheels[:-1]) / TWO_PI
    integral = np.cumsum(error * problem.dt_s, axis=0)
    return problem.kp * error + problem.ki * integral


def bound_row(cell: Any, seed: int, optimum: EpisodeOptimum) -> dict[str, Any]:
    """One episode's oracle row for the comparison: the cell, the env seed, both plans' RMS (m), the replay's, and
    the solves' status and wall time."""
    return {
        "kind": cell.kind, "reference": cell.reference, "disturbance": cell.preset, "start": cell.start, "seed": seed,
        "relaxation_rms_m": optimum.relaxation.rms_m, "setpoint_plan_rms_m": optimum.setpoints.rms_m,
        "setpoint_plan_replayed_rms_m": optimum.setpoints_replayed_rms_m,
        "setpoint_plan_tracked_rms_m": optimum.setpoints_tracked_rms_m,
        "status": f"{optimum.relaxation.status}/{optimum.setpoints.status}",
        "solve_s": optimum.relaxation.solve_s + optimum.setpoints.solve_s,
    }  # fmt: skip


def cell_optimum(cell: Any, seed: int) -> dict[str, Any] | None:
    """The oracle row of a test cell's episode with env seed ``seed`` (``wmr_gym.experiments.testset``), or None
    where it has no bound."""
    from wmr_gym.experiments.testset import TEST_REFERENCES

    env_id, kwargs = TEST_REFERENCES[cell.reference]
    try:
        optimum = solve_episode(env_id, seed, {"start": cell.start}, max_seconds=cell.seconds,
                                disturbance=cell.preset, **kwargs)  # fmt: skip
    except ValueError as exc:
        if "has no bound" in str(exc):
            return None
        raise
    return bound_row(cell, seed, optimum)


def matched_gaps(episode_rows: list[dict], bounds: list[dict], bound: str = "relaxation_rms_m") -> list[tuple]:
    """(row, its gap (RMS - bound) / bound) for each of the comparison's rows (episodes.csv) that a bound
    (``bound_row``) matches by cell and env seed; the steady-state cells are left out (their score is the last
    5 s, not the RMS)."""
    by_episode = {(b["reference"], b["disturbance"], b["start"], int(b["seed"])): float(b[bound]) for b in bounds}
    matched = []
    for row in episode_rows:
        key = (row["reference"], row["disturbance"], row["start"], int(row["seed"]))
        if key in by_episode and row["kind"] != "steady":
            matched.append((row, (float(row["rms_position_error_m"]) - by_episode[key]) / by_episode[key]))
    return matched


def episode_gaps(episode_rows: list[dict], bounds: list[dict], bound: str = "relaxation_rms_m") -> dict:
    """{policy: {training seed: {cell: [each episode's gap]}}} of ``matched_gaps``."""
    gaps: dict[str, dict[str, dict[tuple, list[float]]]] = {}
    for row, gap in matched_gaps(episode_rows, bounds, bound):
        seed = str(row["training_seed"]) if row["training_seed"] not in ("", None) else "-"
        cell = (row["reference"], row["disturbance"], row["start"])
        gaps.setdefault(row["policy"], {}).setdefault(seed, {}).setdefault(cell, []).append(gap)
    return gaps


def optimality_gaps(episode_rows: list[dict], bounds: list[dict], bound: str = "relaxation_rms_m") -> dict:
    """Per policy, its (training seeds, cells) matrix of the mean gap over a cell's episodes (``episode_gaps``), on
    the cells that all its seeds have: {policy: {"cells": labels, "seeds": training seeds, "gaps": array}}."""
    out = {}
    for policy, seeds in episode_gaps(episode_rows, bounds, bound).items():
        labels = sorted(set.intersection(*(set(per_cell) for per_cell in seeds.values())))
        if labels:
            matrix = np.array([[float(np.mean(seeds[s][c])) for c in labels] for s in sorted(seeds)])
            out[policy] = {"cells": ["/".join(c) for c in labels], "seeds": sorted(seeds), "gaps": matrix}
    return out
