"""The MPC's real-time iteration as C, by CasADi's code generation: what the robot's processor would run each period.

    from wmr_gym.export.c_mpc import generate_mpc_c, rti_function
    source = generate_mpc_c(MPCController(), real="float")     # one C file, casadi_real = float

``rti_function(controller)`` is one step of ``wmr_gym.controllers.mpc.MPCController``'s real-time iteration as a
CasADi function ``wmr_mpc_rti(plan, params, duals) -> (plan, duals)``: the Gauss-Newton linearisation of the
tracking residuals over the horizon (the RK4 model with the wheel lag), the box-constrained QP solved by qrqp from
the last active set, the Armijo backtracking on the cost, and the clip to the set-point bounds. The inputs are the
plan of 2 N wheel set-points (the last one, shifted), the parameters (x0, the reference poses, the reference's wheel
speeds and the last applied set-point, as ``MPCController`` builds them) and the QP's duals; the output is the new
plan, whose first two entries are the set-points to apply, and the duals.

Two differences from the Python step, both on the side of cost: the line search evaluates all eight candidate steps
and takes the first that passes (Python stops at it), and there is no cold-started QP retry after a failed warm one
nor a check for a non-finite step (the firmware would keep its shifted plan on a failure flag it does not get here).
"""

from __future__ import annotations

from typing import Any

from wmr_gym.controllers.mpc import LINE_SEARCH_HALVINGS, MPCController

FUNCTION_NAME = "wmr_mpc_rti"
FLOAT_QP_TOLERANCES = (1e-5, 1e-5)  # qrqp's (constr_viol_tol, dual_inf_tol) in float32: its 1e-8 fails 137 of 299
ARMIJO = 1e-4  # as MPCController._solve


def rti_function(controller: MPCController, qp_tolerances: tuple[float, float] | None = None) -> Any:
    """The CasADi Function of one real-time iteration (see the module docstring). ``qp_tolerances``: qrqp's
    (constr_viol_tol, dual_inf_tol) if not its defaults (1e-8, 1e-8), which float32 arithmetic cannot reach."""
    import casadi as ca

    n2 = 2 * controller.horizon_steps
    qp_solver = controller._qp if qp_tolerances is None else controller.qp_solver(qp_tolerances)
    n_params = controller._gauss_newton.size1_in(1)
    plan, params, duals = ca.MX.sym("plan", n2), ca.MX.sym("params", n_params), ca.MX.sym("duals", n2)
    residual, jacobian = controller._gauss_newton(plan, params)
    gradient = ca.mtimes(jacobian.T, residual)
    lower, upper = ca.DM(controller._lower), ca.DM(controller._upper)
    qp = qp_solver(h=ca.mtimes(jacobian.T, jacobian), g=gradient, lbx=lower - plan, ubx=upper - plan,
                        x0=ca.DM.zeros(n2), lam_x0=duals)  # fmt: skip
    step = qp["x"]
    cost, slope = ca.sumsqr(residual), ca.dot(gradient, step)
    alpha = ca.MX(0.5**LINE_SEARCH_HALVINGS)  # what Python's loop leaves when no candidate passes
    for k in reversed(range(LINE_SEARCH_HALVINGS)):  # the first candidate that passes, as the loop finds it
        candidate = 0.5**k
        passes = controller._cost(plan + candidate * step, params) <= cost + ARMIJO * 2.0 * candidate * slope
        alpha = ca.if_else(passes, candidate, alpha)
    new_plan = ca.fmin(ca.fmax(plan + alpha * step, lower), upper)
    return ca.Function(FUNCTION_NAME, [plan, params, duals], [new_plan, qp["lam_x"]],
                       ["plan", "params", "duals"], ["plan_out", "duals_out"])  # fmt: skip


def generate_mpc_c(controller: MPCController, real: str = "float",
                   qp_tolerances: tuple[float, float] | None = None) -> str:  # fmt: skip
    """The C source of ``rti_function(controller)`` with ``casadi_real`` = ``real`` ("float" for the robot, "double"
    to check it against Python): one self-contained file, no allocation, libm only."""
    import casadi as ca

    if real not in ("float", "double"):
        raise ValueError(f"real must be 'float' or 'double', got {real!r}")
    function = rti_function(controller, qp_tolerances)
    generator = ca.CodeGenerator("wmr_mpc.c", {"casadi_real": real, "with_header": False})
    generator.add(function)
    n2, n_params = 2 * controller.horizon_steps, function.size1_in(1)
    entry = f"""
/* One real-time iteration on static work memory: plan (2 N = {n2}), params ({n_params}), duals ({n2}) to the new plan
   (its first two entries the set-points to apply, rad/s) and duals. Returns CasADi's status (0: done). */
static casadi_int wmr_iw[{max(function.sz_iw(), 1)}];
static casadi_real wmr_w[{max(function.sz_w(), 1)}];
int wmr_mpc_step(const casadi_real *plan, const casadi_real *params, const casadi_real *duals, casadi_real *plan_out,
                 casadi_real *duals_out)
{{
    const casadi_real *arg[{max(function.sz_arg(), 3)}] = {{0}};
    casadi_real *res[{max(function.sz_res(), 2)}] = {{0}};
    arg[0] = plan;
    arg[1] = params;
    arg[2] = duals;
    res[0] = plan_out;
    res[1] = duals_out;
    return {FUNCTION_NAME}(arg, res, wmr_iw, wmr_w, 0);
}}
"""
    return str(generator.dump()) + entry


def recorded_iterations(env: Any, controller: MPCController, steps: int, start: str = "paper", seed: int = 0):
    """The Python MPC's single real-time iterations over ``steps`` periods of an episode of ``env`` (from the second
    period on: the first runs its initial iterations): [(plan, params, duals, the new plan, the new duals)], the
    inputs and outputs of ``rti_function``."""
    samples = []
    solve = controller._solve

    def spy(robot, params, iterations):
        before = (robot.plan.copy(), params.copy(), robot.duals.copy())
        solved = solve(robot, params, iterations)
        if iterations == 1 and solved is not None:
            samples.append((*before, solved.copy(), robot.duals.copy()))
        return solved

    controller._solve = spy  # type: ignore[method-assign]
    try:
        obs, _ = env.reset(seed=seed, options={"start": start})
        for _ in range(steps):
            obs, *_ = env.step(controller.predict(obs)[0])
    finally:
        controller._solve = solve  # type: ignore[method-assign]
    return samples


__all__ = ["FLOAT_QP_TOLERANCES", "FUNCTION_NAME", "generate_mpc_c", "recorded_iterations", "rti_function"]
