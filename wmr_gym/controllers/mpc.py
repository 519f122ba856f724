"""Nonlinear model-predictive tracking control on the unicycle model (7)-(8), solved with CasADi.

The controller plans the wheel set-points over a horizon of ``horizon_steps`` intervals of ``step_s`` (15 x 0.1 s
by default) against the reference the env previews (``reference_preview``), and applies the first one. The
wheel-speed limit of the command stage is a hard bound on every planned set-point, so the limiter never has to
intervene. The model is the kinematics (7) driven by the wheel speeds through (8), optionally behind a
first-order lag that stands for the PI loop (29) and the motor (28) (``wheel_lag_s``, fitted: docs/model.md).

The optimisation is single shooting: the decision variables are only the 2 N set-points, the states are the
model's simulation from the current pose (RK4), so the only constraints are simple bounds. Two solvers:

* ``"rti"`` (the default): real-time iteration, one Gauss-Newton step a control period, its box-constrained QP
  solved by CasADi's bundled active-set solver qrqp, warm-started from the previous plan (shifted by one control
  period) and the previous active set. At the first step of an episode it iterates to convergence instead.
* ``"ipopt"``: the same NLP solved to convergence by IPOPT at every step, warm-started from the shifted plan.

A solve that fails (the QP or IPOPT reports failure, or returns non-finite values) falls back to the previous
plan, shifted, and is counted in ``stats["fallbacks"]``. The output is never NaN.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wmr_gym.model.actuators import limit_wheel_setpoints
from wmr_gym.model.checks import check_observation, real, whole

LINE_SEARCH_HALVINGS = 8  # the smallest step tried is 1/256 of Gauss-Newton's
BOUND_MARGIN = 1e-6  # the planned set-points stay this fraction inside the limit: the float32 action keeps them in


def _casadi(needed_by: str = "the MPC") -> Any:
    """CasADi, or an ImportError that names what needs it and the extra which installs it."""
    try:
        import casadi
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(f'{needed_by} needs CasADi: pip install "wmr-gym[mpc]"', name="casadi") from exc
    return casadi


@dataclass(frozen=True)
class MPCWeights:
    """The scales of the tracking cost: each term is (deviation / scale)^2, summed over the horizon.

    position_m: the position error ||p - p_r|| (m); heading_rad: the periodic heading error 2 sin(dtheta / 2)
    (rad), so a heading table that jumps by 2 pi costs nothing; effort_rad_per_s: the set-points' deviation from the
    reference's own wheel speeds (the inverse of (8) on v_r, w_r), in rad/s; rate_rad_per_s: the change of the
    set-points from one interval to the next (and from the last applied one), in rad/s.
    """

    position_m: float = 0.01
    heading_rad: float = 0.2
    effort_rad_per_s: float = 20.0
    rate_rad_per_s: float = 5.0

    def __post_init__(self) -> None:
        for name in ("position_m", "heading_rad", "effort_rad_per_s", "rate_rad_per_s"):
            # within 1e-6 to 1e6 every cost term (deviation / scale)^2 stays far from float64 overflow
            value = real(f"MPCWeights.{name}", getattr(self, name), WEIGHT_RANGE[0], WEIGHT_RANGE[1])
            object.__setattr__(self, name, value)


SOLVERS = ("rti", "ipopt")
WEIGHT_RANGE = (1e-6, 1e6)  # the cost's scales, in their units
MAX_HORIZON_STEPS = 200
MAX_SUBSTEPS = 20
MAX_RK4_STEPS = 1000  # horizon_steps * substeps: the size of the CasADi graph built (seconds to build at 1000)
MAX_STEP_S = 1.0


class MPCController:
    """Nonlinear MPC with SB3's ``predict`` protocol; it needs the env's reference preview.

    Build it with ``MPCController.for_env(env)`` (a WMRTrack env, wrapped or not, or its native vector env), then
    call ``predict(obs)`` on each observation the env returns, as with any policy. It reads the robot's geometry,
    its set-point limit and control period from the env, and at every call the reference over the horizon
    (``env.unwrapped.reference_preview``) and the episode step (``elapsed_steps``, to start each episode afresh).
    The observation's error state (10) and the current reference pose give the pose the robot believes it has.

    Args:
        horizon_steps: N, the number of intervals planned (15: 1.5 s ahead; 20 tracks no better and costs 40 %
            more time per step).
        step_s: the interval of the plan in s (0.1): it must be a whole number of control periods.
        weights: ``MPCWeights``, the scales of the cost.
        wheel_lag_s: time constant in s of the first-order wheel response to a set-point (the PI loop and the
            motor); None plans with wheels that reach their set-point at once. When the observation has no
            measured wheel speeds, the controller runs the same lag on its own commands to estimate them.
        solver: "rti" (real-time iteration with qrqp) or "ipopt".
        max_qp_iterations: qrqp's iteration limit (RTI); ipopt_max_iterations: IPOPT's.
        initial_iterations: Gauss-Newton iterations at the first step of an episode (RTI).
        iterations_per_step: Gauss-Newton iterations at every later step (1: real-time iteration).
        substeps: RK4 steps per interval of the plan (1: two give the same tracking to 0.01 mm).

    Bounds: horizon_steps <= 200, substeps <= 20 and their product <= 1000, step_s <= 1 s, the weights' scales within
    [1e-6, 1e6]; a plan whose linearisation is not finite counts as a solver fallback (the shifted last plan acts).
    """

    def __init__(
        self,
        horizon_steps: int = 15,
        step_s: float = 0.1,
        weights: MPCWeights | None = None,
        wheel_lag_s: float | None = 0.1,
        solver: str = "rti",
        max_qp_iterations: int = 200,
        ipopt_max_iterations: int = 100,
        initial_iterations: int = 20,
        iterations_per_step: int = 1,
        substeps: int = 1,
        *,
        wheel_radius_m: float = 0.0315,
        wheel_separation_m: float = 0.09,
        setpoint_limit_rad_per_s: float = 12.3,
        control_dt_s: float = 0.01,
    ) -> None:
        self.horizon_steps = whole("horizon_steps", horizon_steps, 1, MAX_HORIZON_STEPS)
        self.step_s = real("step_s", step_s, 0.0, MAX_STEP_S, low_open=True, unit="s")
        self.weights = MPCWeights() if weights is None else weights
        if not isinstance(self.weights, MPCWeights):
            raise TypeError(f"weights must be an MPCWeights, got {weights!r}")
        self.wheel_lag_s = None if wheel_lag_s is None else real("wheel_lag_s", wheel_lag_s, 0.0, low_open=True)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        self.solver = solver
        self.max_qp_iterations = whole("max_qp_iterations", max_qp_iterations, 1, 10_000)
        self.ipopt_max_iterations = whole("ipopt_max_iterations", ipopt_max_iterations, 1, 10_000)
        self.initial_iterations = whole("initial_iterations", initial_iterations, 1, 1000)
        self.iterations_per_step = whole("iterations_per_step", iterations_per_step, 1, 100)
        self.substeps = whole("substeps", substeps, 1, MAX_SUBSTEPS)
        if self.horizon_steps * self.substeps > MAX_RK4_STEPS:
            raise ValueError(f"horizon_steps * substeps must be at most {MAX_RK4_STEPS} (the RK4 steps of the plan), "
                             f"got {self.horizon_steps} * {self.substeps}")  # fmt: skip
        self.wheel_radius_m = real("wheel_radius_m", wheel_radius_m, 0.0, low_open=True)
        self.wheel_separation_m = real("wheel_separation_m", wheel_separation_m, 0.0, low_open=True)
        self.setpoint_limit_rad_per_s = real("setpoint_limit_rad_per_s", setpoint_limit_rad_per_s, 0.0, low_open=True)
        self.control_dt_s = real("control_dt_s", control_dt_s, 0.0, low_open=True)
        ratio = self.step_s / self.control_dt_s
        if abs(ratio - round(ratio)) > 1e-6 * max(ratio, 1.0) or round(ratio) < 1:  # float32 periods divide too
            raise ValueError(
                f"step_s must be a whole number of control periods ({self.control_dt_s} s), got {step_s!r}"
            )
        self.stride = int(round(ratio))
        self.max_linear_speed_m_per_s = self.wheel_radius_m * self.setpoint_limit_rad_per_s
        limit, r = self.setpoint_limit_rad_per_s, self.wheel_radius_m
        self.max_angular_speed_rad_per_s = 2.0 * r * limit / self.wheel_separation_m
        self.env: Any = None
        self.stats: dict[str, Any] = {"solves": 0, "fallbacks": 0, "solve_times_s": []}
        self._robots: list[_RobotState] = []
        self._build()

    # Construction ------------------------------------------------------------------------------------------
    @classmethod
    def for_env(cls, env: Any, **options: Any) -> MPCController:
        """An MPC for ``env`` (single or vector WMRTrack env): its robot, limits, control period and preview."""
        target = getattr(env, "unwrapped", env)
        if not (hasattr(target, "reference_preview") and hasattr(target, "params")):
            raise ValueError(
                f"MPCController.for_env needs a WMRTrack env or its native vector env (with reference_preview), "
                f"got {env!r}"
            )
        p = target.params
        controller = cls(
            **options,
            wheel_radius_m=p.wheel_radius_m,
            wheel_separation_m=p.wheel_separation_m,
            setpoint_limit_rad_per_s=p.wheel_setpoint_limit_rad_per_s,
            control_dt_s=p.control_dt_s,
        )
        return controller.bind(env)

    def bind(self, env: Any) -> MPCController:
        """Read the reference preview from ``env`` from now on (the robot parameters stay those given)."""
        target = getattr(env, "unwrapped", env)
        if not hasattr(target, "reference_preview"):
            raise ValueError(f"the env has no reference_preview: {env!r}")
        self.env = target
        self._extras = tuple(getattr(target, "extra_observations", ()))
        self._robots = []
        return self

    def _build(self) -> None:
        ca = _casadi()

        n, h, lag = self.horizon_steps, self.step_s, self.wheel_lag_s
        r, sep, w = self.wheel_radius_m, self.wheel_separation_m, self.weights
        nx = 3 if lag is None else 5
        U = ca.SX.sym("U", 2, n)  # wheel set-points (right, left) of each interval, rad/s
        x0 = ca.SX.sym("x0", nx)  # pose (x, y, theta) [+ wheel speeds (right, left)]
        ref = ca.SX.sym("ref", 3, n)  # reference poses at the ends of the intervals
        u_ref = ca.SX.sym("u_ref", 2, n)  # the reference's wheel speeds at the starts of the intervals
        u_last = ca.SX.sym("u_last", 2)  # the set-points applied in the last control period

        def f(x, u):
            wheels = u if lag is None else x[3:5]
            v = r * (wheels[0] + wheels[1]) / 2.0  # (8)
            omega = r * (wheels[0] - wheels[1]) / sep  # (8)
            dx = [v * ca.cos(x[2]), v * ca.sin(x[2]), omega]  # (7)
            if lag is not None:
                dx += [(u[0] - x[3]) / lag, (u[1] - x[4]) / lag]
            return ca.vertcat(*dx)

        dt = h / self.substeps
        x = x0
        residuals = []
        for k in range(n):
            u = U[:, k]
            for _ in range(self.substeps):  # classical Runge-Kutta
                k1 = f(x, u)
                k2 = f(x + dt / 2 * k1, u)
                k3 = f(x + dt / 2 * k2, u)
                k4 = f(x + dt * k3, u)
                x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            previous = u_last if k == 0 else U[:, k - 1]
            residuals += [
                (x[0] - ref[0, k]) / w.position_m,
                (x[1] - ref[1, k]) / w.position_m,
                2.0 * ca.sin((x[2] - ref[2, k]) / 2.0) / w.heading_rad,  # periodic in the heading error
                (u - u_ref[:, k]) / w.effort_rad_per_s,
                (u - previous) / w.rate_rad_per_s,
            ]
        res = ca.vertcat(*residuals)
        u_flat = ca.reshape(U, 2 * n, 1)
        params = ca.vertcat(x0, ca.reshape(ref, 3 * n, 1), ca.reshape(u_ref, 2 * n, 1), u_last)
        self._gauss_newton = ca.Function("gauss_newton", [u_flat, params], [res, ca.jacobian(res, u_flat)])
        self._cost = ca.Function("cost", [u_flat, params], [ca.sumsqr(res)])
        self._qp = self.qp_solver()
        self._nlp = None
        if self.solver == "ipopt":
            self._nlp = ca.nlpsol(
                "mpc_nlp", "ipopt", {"x": u_flat, "p": params, "f": ca.sumsqr(res)},
                {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "error_on_fail": False,
                 "ipopt.max_iter": self.ipopt_max_iterations, "ipopt.tol": 1e-10,
                 "ipopt.warm_start_init_point": "yes"},
            )  # fmt: skip
        bound = self.setpoint_limit_rad_per_s * (1.0 - BOUND_MARGIN)
        self._lower = np.full(2 * n, -bound)
        self._upper = np.full(2 * n, bound)

    def qp_solver(self, tolerances: tuple[float, float] | None = None) -> Any:
        """qrqp on the dense box-constrained QP of one Gauss-Newton step: 2 N variables, no linear constraints.
        ``tolerances``: its (constr_viol_tol, dual_inf_tol) in place of its defaults (1e-8 each)."""
        import casadi as ca

        n2 = 2 * self.horizon_steps
        options: dict[str, Any] = {"print_iter": False, "print_header": False, "print_info": False,
                                   "error_on_fail": False, "max_iter": self.max_qp_iterations}  # fmt: skip
        if tolerances is not None:
            options |= {"constr_viol_tol": tolerances[0], "dual_inf_tol": tolerances[1]}
        return ca.conic("mpc_qp", "qrqp", {"h": ca.Sparsity.dense(n2, n2), "a": ca.Sparsity(0, n2)}, options)

    # The policy protocol -----------------------------------------------------------------------------------
    @property
    def episode_fallbacks(self) -> list[int]:
        """Fallbacks of each robot in its current (or last) episode."""
        return [robot.fallbacks for robot in self._robots]

    def applied(self, actions: ArrayLike) -> None:
        """Tell the controller which action(s) (..., 2), normalised as the env's, were applied at its last call,
        where another policy drives (DAgger's expert labels a student's states): its memory of the last set-point
        (the cost's rate term) and its wheel-speed estimate then follow the applied command, not its own."""
        rows = np.atleast_2d(np.asarray(actions, dtype=np.float64))
        if rows.shape != (len(self._robots), 2) or not np.all(np.isfinite(rows)):
            raise ValueError(f"actions must be finite, of shape ({len(self._robots)}, 2) for the robots of the last "
                             f"call, got shape {rows.shape}")  # fmt: skip
        r, sep, limit = self.wheel_radius_m, self.wheel_separation_m, self.setpoint_limit_rad_per_s
        for robot, (a_v, a_w) in zip(self._robots, np.clip(rows, -1.0, 1.0), strict=True):
            v, w = a_v * self.max_linear_speed_m_per_s, a_w * self.max_angular_speed_rad_per_s
            u = np.array(limit_wheel_setpoints(float(v), float(w), r, sep, limit))  # the env's command stage
            robot.last = u
            if self.wheel_lag_s is not None:
                gain = 1.0 - math.exp(-self.control_dt_s / self.wheel_lag_s)
                robot.wheels = robot.wheels_before + gain * (u - robot.wheels_before)

    def reset(self) -> None:
        """Forget the plans and the statistics (a new evaluation)."""
        self._robots = []
        self.stats = {"solves": 0, "fallbacks": 0, "solve_times_s": []}

    def predict(
        self, observation: ArrayLike, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[NDArray[np.float32], Any]:
        """SB3's protocol: the normalised float32 action(s) (..., 2) for the env's current observation(s)."""
        if self.env is None:
            raise ValueError("the MPC has no env to preview the reference from; build it with for_env(env)")
        obs = np.asarray(observation, dtype=np.float64)
        batched = obs.ndim == 2
        rows = obs if batched else obs[None]
        if rows.ndim != 2 or rows.shape[-1] < 5:
            raise ValueError(f"observation must have shape (d,) or (N, d) with d >= 5, got {obs.shape}")
        check_observation(rows, 5)
        preview = self.env.reference_preview(self.horizon_steps + 1, self.stride)
        steps = np.atleast_1d(self.env.elapsed_steps)
        if preview.ndim == 2:
            preview = preview[None]
        if len(preview) != len(rows):
            raise ValueError(f"{len(rows)} observations for an env of {len(preview)} robots")
        while len(self._robots) < len(rows):
            self._robots.append(_RobotState())
        actions = np.empty((len(rows), 2))
        for i, row in enumerate(rows):
            actions[i] = self._act(self._robots[i], row, preview[i], int(steps[i]))
        clipped = np.clip(actions, -1.0, 1.0).astype(np.float32)
        return (clipped if batched else clipped[0]), state

    # One robot ---------------------------------------------------------------------------------------------
    def _act(self, robot: _RobotState, obs: NDArray[np.float64], preview: NDArray[np.float64], step: int):
        n = self.horizon_steps
        r, sep = self.wheel_radius_m, self.wheel_separation_m
        xe, ye, te = obs[:3]
        xr, yr, tr = preview[0, :3]
        theta = tr - te
        c, s = math.cos(theta), math.sin(theta)
        pose = [xr - (c * xe - s * ye), yr - (s * xe + c * ye), theta]  # (10) inverted
        fresh = step == 0 or robot.plan is None or step < robot.step
        # the reference's heading continued from the robot's: the table may jump by 2 pi, the model does not
        headings = np.unwrap(np.concatenate([[theta + te], preview[1:, 2]]))[1:]
        v_r, w_r = preview[:-1, 3], preview[:-1, 4]
        u_ref = np.stack([(v_r + w_r * sep / 2.0) / r, (v_r - w_r * sep / 2.0) / r])  # (8) inverted
        if fresh:
            robot.fallbacks = 0
            robot.wheels = np.zeros(2)  # every episode starts at rest
            robot.last = np.zeros(2)
            robot.plan = np.clip(u_ref.T.reshape(-1), self._lower, self._upper)
            robot.duals = np.zeros(2 * n)
        elif step > robot.step and robot.plan is not None:  # shift the plan by the periods since the last call
            robot.plan = _shift(robot.plan, (step - robot.step) / self.stride)
        robot.step = step
        wheels = self._measured_wheels(obs, robot)
        x0 = pose if self.wheel_lag_s is None else pose + list(wheels)
        params = np.concatenate([x0, np.stack([preview[1:, 0], preview[1:, 1], headings]).T.reshape(-1),
                                 u_ref.T.reshape(-1), robot.last])  # fmt: skip
        started = time.perf_counter()
        solved = self._solve(robot, params, self.initial_iterations if fresh else self.iterations_per_step)
        self.stats["solve_times_s"].append(time.perf_counter() - started)
        self.stats["solves"] += 1
        if solved is None:
            self.stats["fallbacks"] += 1
            robot.fallbacks += 1
            solved = robot.plan  # the shifted previous plan
        robot.plan = solved
        u = solved[:2]
        robot.last = u.copy()
        robot.wheels_before = robot.wheels
        if self.wheel_lag_s is not None:  # the lag the model assumes, run on the set-point now applied
            robot.wheels = robot.wheels + (1.0 - math.exp(-self.control_dt_s / self.wheel_lag_s)) * (u - robot.wheels)
        v = r * (u[0] + u[1]) / 2.0  # (8)
        w = r * (u[0] - u[1]) / sep  # (8)
        return np.array([v / self.max_linear_speed_m_per_s, w / self.max_angular_speed_rad_per_s])

    def _measured_wheels(self, obs: NDArray[np.float64], robot: _RobotState) -> NDArray[np.float64]:
        if "wheel_speeds" in self._extras:  # measured, over the no-load top speed
            offset = 5 + 2 * self._extras.index("wheel_speeds")
            return obs[offset : offset + 2] * self.env.params.max_wheel_speed_rad_per_s
        return robot.wheels

    def _solve(self, robot: _RobotState, params: NDArray[np.float64], iterations: int):
        """The plan after ``iterations`` Gauss-Newton steps (RTI) or IPOPT's solution; None if it failed."""
        assert robot.plan is not None  # set at the episode's first step
        plan = robot.plan.copy()
        if self._nlp is not None:
            result = self._nlp(x0=plan, p=params, lbx=self._lower, ubx=self._upper, lam_x0=robot.duals)
            solution = np.asarray(result["x"]).ravel()
            if not (self._nlp.stats()["success"] and np.all(np.isfinite(solution))):
                return None
            robot.duals = np.asarray(result["lam_x"]).ravel()
            return solution
        for _ in range(iterations):
            residual, jacobian = self._gauss_newton(plan, params)
            residual, jacobian = np.asarray(residual).ravel(), np.asarray(jacobian)  # DM to arrays
            if not (np.all(np.isfinite(residual)) and np.all(np.isfinite(jacobian))):
                return None  # diverged (the model left the range of float64): a fallback, counted by the caller
            gradient = jacobian.T @ residual
            qp = {"h": jacobian.T @ jacobian, "g": gradient, "lbx": self._lower - plan, "ubx": self._upper - plan,
                  "x0": np.zeros_like(plan)}  # fmt: skip
            result = self._qp(**qp, lam_x0=robot.duals)  # warm: the last active set
            if not self._qp.stats()["success"]:
                result = self._qp(**qp)  # cold, before giving up
            step = np.asarray(result["x"]).ravel()
            if not (self._qp.stats()["success"] and np.all(np.isfinite(step))):
                return None
            robot.duals = np.asarray(result["lam_x"]).ravel()
            # backtracking (Armijo) on the cost: Gauss-Newton's full step overshoots while the errors are large
            cost, slope, alpha = float(residual @ residual), float(gradient @ step), 1.0
            for _ in range(LINE_SEARCH_HALVINGS):
                if float(self._cost(plan + alpha * step, params)) <= cost + 1e-4 * 2.0 * alpha * slope:
                    break
                alpha *= 0.5
            plan = np.clip(plan + alpha * step, self._lower, self._upper)
            if alpha * np.max(np.abs(step)) < 1e-6:
                break
        return plan


class _RobotState:
    """One robot's plan between calls: set-points (2 N,), QP duals, last set-point, wheel-speed estimate."""

    def __init__(self) -> None:
        self.plan: NDArray[np.float64] | None = None
        self.duals = np.zeros(0)
        self.last = np.zeros(2)
        self.wheels = np.zeros(2)
        self.wheels_before = np.zeros(2)  # the estimate before the last call's update (for applied())
        self.step = 0
        self.fallbacks = 0  # in the current episode


def _shift(plan: NDArray[np.float64], intervals: float) -> NDArray[np.float64]:
    """The plan (2 N,) moved ``intervals`` (a fraction or more) earlier, the last set-point held."""
    u = plan.reshape(-1, 2)
    grid = np.arange(len(u)) + intervals
    return np.stack([np.interp(grid, np.arange(len(u)), u[:, j]) for j in range(2)], axis=-1).reshape(-1)


__all__ = ["SOLVERS", "MPCController", "MPCWeights"]
