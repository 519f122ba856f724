"""One registry of controller names: a new law is one entry, and every part of the suite then knows it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import wmr_gym  # noqa: F401
from wmr_gym.controllers import TrackingController
from wmr_gym.controllers.registry import (
    REGISTRY,
    ControllerEntry,
    controller_entry,
    controller_names,
    register_controller,
    unregister_controller,
)


class ProportionalLaw(TrackingController):
    """A toy law: the feedforward plus a proportional pull on x_e and y_e."""

    def __init__(self, k: float = 2.0) -> None:
        self.k = k

    def command(self, error, v_r, w_r):
        e = np.asarray(error, dtype=np.float64)
        v = np.asarray(v_r) * np.cos(e[..., 2]) + self.k * e[..., 0]
        return np.stack([v, np.asarray(w_r) + self.k * e[..., 1]], axis=-1)


@pytest.fixture
def toy_law():
    entry = register_controller(ControllerEntry("toy_p", ProportionalLaw, "the toy P law", "toy_p",
                                                residual_base=True, in_comparison=True))  # fmt: skip
    yield entry
    unregister_controller("toy_p")


def test_the_shipped_names_and_their_roles():
    assert list(REGISTRY) == ["smc", "smc_tuned", "kanayama", "kanayama_tuned", "kanayama_tuned_ahead", "mpc",
                              "feedforward"]  # fmt: skip
    assert controller_names(reads_ahead=True) == ("kanayama_tuned_ahead",)
    assert controller_names(residual_base=True) == ("smc", "smc_tuned", "kanayama", "kanayama_tuned", "feedforward")
    assert controller_names(in_comparison=True) == ("smc", "smc_tuned", "kanayama", "kanayama_tuned", "mpc")
    assert controller_entry("smc_tuned").build().eta2 != controller_entry("smc").build().eta2  # the tuned gains


def test_a_name_not_registered_is_refused_with_a_suggestion():
    with pytest.raises(ValueError, match=r"controller must be one of .*got 'smc_tunde' \(did you mean 'smc_tuned'\?\)"):
        controller_entry("smc_tunde")
    with pytest.raises(ValueError, match="registered already"):
        register_controller(REGISTRY["smc"])


def test_a_new_law_is_one_entry(toy_law):
    from wmr_gym.experiments.rollouts import evaluate
    from wmr_gym.export.c_float import generate_c
    from wmr_gym.rl.policies import load_policy, policy_names
    from wmr_gym.rl.residual import ResidualControl, base_controllers

    assert "toy_p" in policy_names() and "toy_p" in base_controllers()
    policy = load_policy("toy_p")
    [result] = evaluate("toy_p", "WMRTrack-v0", seeds=[0], start="paper")  # by name, like any policy
    assert not result["terminated"] and result["mean_position_error_last_5s_m"] < 0.1  # it tracks, roughly
    env = ResidualControl(gym.make("WMRTrack-v0"), controller="toy_p")  # a residual base by name
    obs, _ = env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert np.array_equal(info["base_action"], load_policy("toy_p", env=env).predict(obs)[0])
    with pytest.raises(ValueError, match=r"cannot export the toy_p controller: it brings no C .*the C export has "):
        generate_c(policy)  # no c_law: the export says which laws it has
