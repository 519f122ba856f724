"""The MPC's real-time iteration as generated C (wmr_gym.export.c_mpc) against the Python step on sampled states,
and a closed loop driven by the float32 C step."""

from __future__ import annotations

import ctypes
import subprocess

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.controllers.mpc import MPCController
from wmr_gym.export.c_mpc import FLOAT_QP_TOLERANCES, generate_mpc_c, recorded_iterations, rti_function

from .test_export import COMPILER, needs_compiler

pytest.importorskip("casadi")


def sampled_steps(steps: int = 120, start: str = "random"):
    """(the MPC, its single iterations over an episode: wmr_gym.export.c_mpc.recorded_iterations)."""
    env = gym.make("WMRTrack-v0")
    controller = MPCController.for_env(env)
    return controller, recorded_iterations(env, controller, steps, start)


def c_step(tmp_path, controller, real: str, tolerances=None):
    """The generated step compiled for this machine: a function (plan, params, duals) -> (plan, duals, status)."""
    source = tmp_path / f"wmr_mpc_{real}.c"
    source.write_text(generate_mpc_c(controller, real, tolerances))
    library = tmp_path / f"wmr_mpc_{real}.so"
    subprocess.run([COMPILER, "-std=c99", "-O1", "-shared", "-fPIC", "-o", str(library), str(source), "-lm"],
                   check=True, capture_output=True)  # fmt: skip
    lib = ctypes.CDLL(str(library))
    scalar, dtype = (ctypes.c_double, np.float64) if real == "double" else (ctypes.c_float, np.float32)
    pointer = ctypes.POINTER(scalar)

    def step(plan, params, duals):
        inputs = [np.ascontiguousarray(x, dtype) for x in (plan, params, duals)]
        plan_out, duals_out = np.zeros(len(plan), dtype), np.zeros(len(duals), dtype)
        status = lib.wmr_mpc_step(*(x.ctypes.data_as(pointer) for x in inputs), plan_out.ctypes.data_as(pointer),
                                  duals_out.ctypes.data_as(pointer))  # fmt: skip
        return plan_out.astype(np.float64), duals_out.astype(np.float64), status

    return step


def test_the_casadi_function_of_one_iteration_is_the_python_step():
    controller, samples = sampled_steps(60)
    function = rti_function(controller)
    for plan, params, duals, expected, expected_duals in samples:
        new_plan, new_duals = function(plan, params, duals)
        assert np.abs(np.asarray(new_plan).ravel() - expected).max() < 1e-9
        assert np.abs(np.asarray(new_duals).ravel() - expected_duals).max() < 1e-6


@needs_compiler
@pytest.mark.slow
def test_the_generated_c_in_double_is_the_python_step_and_in_float_keeps_the_loop(tmp_path):
    controller, samples = sampled_steps(120)
    exact = c_step(tmp_path, controller, "double")
    for plan, params, duals, expected, _ in samples:
        new_plan, _, status = exact(plan, params, duals)
        assert status == 0 and np.abs(new_plan - expected).max() < 1e-9  # measured 5e-14 rad/s
    single = c_step(tmp_path, controller, "float", FLOAT_QP_TOLERANCES)
    errors = []
    for plan, params, duals, expected, _ in samples:
        new_plan, _, status = single(plan, params, duals)
        assert status == 0
        errors.append(np.abs(new_plan[:2] - expected[:2]).max())
    assert np.median(errors) < 1e-4  # rad/s of the applied set-points (measured 3e-6; the worst 0.13 at the start)

    # the paper's scenario for 5 s, every iteration the float32 C step's: it tracks as the Python MPC does
    def solve_in_c(robot, params, iterations):
        plan, duals = robot.plan, robot.duals
        for _ in range(iterations):
            plan, duals, status = single(plan, params, duals)
            assert status == 0
        robot.duals = duals
        return plan

    errors_by = {}
    for driver in ("python", "c"):
        env = gym.make("WMRTrack-v0", max_episode_steps=500)
        mpc = MPCController.for_env(env)
        if driver == "c":
            mpc._solve = solve_in_c
        obs, info = env.reset(seed=0, options={"start": "paper"})
        distances = []
        for _ in range(500):
            obs, _, terminated, truncated, info = env.step(mpc.predict(obs)[0])
            distances.append(info["position_error"])
        errors_by[driver] = np.array(distances)
    gap = np.abs(errors_by["c"] - errors_by["python"])
    print(f"float32 C against Python, paper's scenario, 5 s: the position errors differ by {1000 * gap.max():.3f} mm "
          f"at most; last second {1000 * errors_by['c'][-100:].mean():.3f} mm against "
          f"{1000 * errors_by['python'][-100:].mean():.3f} mm")
    assert gap.max() < 1e-3  # m (measured 0.065 mm)
    last = {driver: errors[-100:].mean() for driver, errors in errors_by.items()}
    assert abs(last["c"] - last["python"]) < 0.05 * last["python"]  # measured 2.298 against 2.299 mm
