"""Every trajectory bit for bit what it was when tests/data/trajectory_pins.npz was recorded (see trajectory_pins)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.trajectory_pins import PINS, compute, platform_fingerprint


@pytest.fixture(scope="module")
def recorded_and_now():
    recorded = dict(np.load(PINS))
    return recorded, compute()


def test_the_pins_cover_every_id_and_both_autoreset_modes(recorded_and_now):
    recorded, now = recorded_and_now
    assert set(recorded) - {"platform"} == set(now)
    from wmr_gym.registration import ENV_IDS

    for env_id in ENV_IDS:
        assert recorded[f"{env_id}/pose"].shape == (2001, 3)  # whole 20 s episodes
        assert f"{env_id}/sha256/info/voltages" in recorded  # every info key is pinned
    assert "vector/same_step/sha256/obs" in recorded and "vector/next_step/sha256/obs" in recorded


def test_trajectories_are_unchanged(recorded_and_now):
    recorded, now = recorded_and_now
    same_platform = str(recorded["platform"]) == platform_fingerprint()
    for key, value in now.items():
        if "/sha256/" in key:
            if same_platform:
                assert str(recorded[key]) == str(value), f"{key} changed"
        elif same_platform:
            np.testing.assert_array_equal(value, recorded[key], err_msg=key)
        else:  # another libm or SIMD: the last bits may differ, metres may not
            np.testing.assert_allclose(value, recorded[key], rtol=0, atol=1e-9, err_msg=key)
