import math

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

from tests.conftest import paper_run
from wmr_gym.controllers import KanayamaController, SlidingModeController, saturation
from wmr_gym.experiments.rollouts import run_episode
from wmr_gym.model.kinematics import error_dynamics


def law_by_matrices(error, v_r, w_r, c1=0.6, eta=(1.2, 0.1), delta=(0.05, 0.01)):
    """(21) as written: u = -E^-1 (J_n f + eta sat(sigma/delta)), E = J_n B, with J_n of (22) as corrected."""
    xe, ye, te = error
    s = 1.0 if v_r >= 0 else -1.0
    sigma = np.array([c1 * te + s * math.atan(ye), xe])
    jn = np.array([[0.0, s / (1 + ye**2), c1], [1.0, 0.0, 0.0]])
    b = np.array([[-1.0, ye], [0.0, -xe], [0.0, -1.0]])
    f = np.array([v_r * math.cos(te), v_r * math.sin(te), w_r])
    sat = [np.sign(sigma[i]) if delta[i] == 0 else np.clip(sigma[i] / delta[i], -1, 1) for i in range(2)]
    return -np.linalg.solve(jn @ b, jn @ f + np.array(eta) * sat)


def test_first_command_of_the_paper_scenario_by_hand():
    # docs/paper.md: at e(0) = (0.2, 0.3, pi/4) the SMC asks for v = 0.91 m/s and w = 2.12 rad/s
    v, w = SlidingModeController().command([0.2, 0.3, math.pi / 4], 0.25, 0.5)
    # by hand: sigma1 = 0.6 pi/4 + atan 0.3 = 0.7625 -> sat = 1; sigma2 = 0.2 -> sat = 1
    w_hand = (0.25 * math.sin(math.pi / 4) + 1.09 * (0.6 * 0.5 + 1.2)) / (0.6 * 1.09 + 0.2)
    assert w == pytest.approx(w_hand, rel=1e-12)
    assert w == pytest.approx(2.1215, abs=1e-4)
    assert v == pytest.approx(0.25 * math.cos(math.pi / 4) + 0.3 * w_hand + 0.1, rel=1e-12)


@pytest.mark.parametrize("v_r", [0.25, -0.25, 0.1, -0.4])
@pytest.mark.parametrize("delta", [(0.05, 0.01), (0.0, 0.0)])
def test_closed_form_equals_the_matrix_law_21(v_r, delta):
    rng = np.random.default_rng(0)
    controller = SlidingModeController(delta1=delta[0], delta2=delta[1])
    for _ in range(50):
        e = rng.uniform([-0.3, -0.5, -1.0], [0.3, 0.5, 1.0])
        w_r = rng.uniform(-0.6, 0.6)
        assert controller.in_domain(e, v_r)
        assert controller.command(e, v_r, w_r) == pytest.approx(law_by_matrices(e, v_r, w_r, delta=delta), rel=1e-10)


@pytest.mark.parametrize("v_r", [0.25, -0.25])
def test_reaching_law_25_holds_along_the_error_model_14(v_r):
    """d(sigma)/dt = -eta sat(sigma/delta) along (14) under the control, by finite differences; (27) for v_r < 0."""
    controller = SlidingModeController()
    rng = np.random.default_rng(1)
    h = 1e-7
    for _ in range(30):
        e = rng.uniform([-0.3, -0.5, -1.0], [0.3, 0.5, 1.0])
        w_r = rng.uniform(-0.5, 0.5)
        u = controller.command(e, v_r, w_r)
        e_next = e + h * error_dynamics(e, v_r, w_r, u)
        rate = (controller.sliding_surface(e_next, v_r) - controller.sliding_surface(e, v_r)) / h
        sigma = controller.sliding_surface(e, v_r)
        expected = -np.array([1.2 * saturation(sigma[0], 0.05), 0.1 * saturation(sigma[1], 0.01)])
        assert rate == pytest.approx(expected, abs=1e-5)


def test_batched_command_equals_per_state():
    rng = np.random.default_rng(2)
    e = rng.uniform(-0.5, 0.5, (64, 3))
    v_r = rng.choice([-0.25, 0.25], 64)
    w_r = rng.uniform(-0.5, 0.5, 64)
    for controller in (SlidingModeController(), KanayamaController()):
        batch = controller.command(e, v_r, w_r)
        assert batch.shape == (64, 2)
        for i in range(64):
            assert np.array_equal(batch[i], controller.command(e[i], v_r[i], w_r[i]))


def test_never_nan_near_the_singular_set_or_outside_the_domain():
    controller = SlidingModeController()
    xs = np.linspace(-3, 3, 601)
    e = np.stack([xs, np.full_like(xs, 0.0), np.full_like(xs, 0.3)], axis=-1)
    for v_r in (0.25, -0.25):
        u = controller.command(e, np.full_like(xs, v_r), np.full_like(xs, 0.5))
        assert np.all(np.isfinite(u))
    # exactly on the singular set x_e = -c1 (1 + y_e^2)
    u = controller.command([-0.6 * 1.04, 0.2, 0.1], 0.25, 0.5)
    assert np.all(np.isfinite(u))
    assert not controller.in_domain([-0.7, 0.0, 0.0], 0.25)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"c1": 0.5}, "c1"),
        ({"eta1": 0.0}, "eta1"),
        ({"eta2": -1.0}, "eta2"),
        ({"delta1": -0.01}, "delta1"),
        ({"delta2": float("nan")}, "delta2"),
    ],
)
def test_bad_gains_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SlidingModeController(**kwargs)
    with pytest.raises(ValueError, match="ky"):
        KanayamaController(ky=0.0)


def test_smc_tracks_the_paper_circle_in_wmrtrack(smc_paper_record):
    record = smc_paper_record
    after_15 = record.time >= 15.0
    assert record.position_error[after_15].max() < 0.02
    assert not record.terminated and record.time[-1] == pytest.approx(20.0)


def test_kanayama_converges_too():
    record = paper_run(KanayamaController)
    assert record.position_error[record.time >= 15.0].max() < 0.02


def test_evaluate_policy_runs_the_smc_unchanged():
    env = Monitor(gym.make("WMRTrack-v0", start="paper"))
    controller = SlidingModeController.for_env(env)
    mean, std = evaluate_policy(controller, env, n_eval_episodes=1)
    # evaluate_policy's return equals the sum of the rewards of the same episode run by hand
    record = run_episode(gym.make("WMRTrack-v0", start="paper"), controller)
    assert mean == pytest.approx(float(np.sum(record.reward[1:])), rel=1e-9) and std == 0.0
    # and it is what tracking is worth: below 2000 by the transient's costs (9.5 s to settle: over 100 lost),
    # far above a robot that stands still (its error grows to the circle's diameter, 1 m: lost within 10 s)
    assert 1000 < mean < 1900


def test_predict_needs_limits_and_follows_the_sb3_shape_protocol():
    with pytest.raises(ValueError, match="limits"):
        SlidingModeController().predict(np.zeros(5, np.float32))
    controller = SlidingModeController().with_limits(0.387, 8.6)
    action, state = controller.predict(np.zeros((4, 5), np.float32))
    assert action.shape == (4, 2) and action.dtype == np.float32 and state is None


def test_the_tuned_gains_reproduce_their_validation_score():
    """baselines/tune.py's best gains, shipped in wmr_gym/controllers/tuned_gains.json, give the validation return
    the tuning recorded, to the last digit, and load_policy("smc_tuned") uses them."""
    import json

    from wmr_gym.experiments.tuning import validation_score
    from wmr_gym.rl.policies import TUNED_GAINS, load_policy

    shipped = json.loads(TUNED_GAINS.read_text())
    gains = shipped["smc"]["gains"]
    assert validation_score("smc", gains)["validation_return"] == shipped["smc"]["validation_return"]
    controller = load_policy("smc_tuned").controller
    assert (controller.c1, controller.eta2) == (gains["c1"], gains["eta2"])
    assert load_policy("kanayama_tuned").controller.ky == shipped["kanayama"]["gains"]["ky"]
