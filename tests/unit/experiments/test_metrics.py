import types

import numpy as np
import pytest

from wmr_gym.experiments.metrics import settling_time, total_variation, tracking_metrics


def hand_record():
    # 11 samples at dt = 1 s; the position error falls 0.5 -> 0 and jumps once
    d = np.array([0.5, 0.4, 0.3, 0.2, 0.015, 0.03, 0.012, 0.009, 0.005, 0.004, 0.003])
    error = np.zeros((11, 3))
    error[:, 0] = d
    error[:, 2] = 0.1
    voltages = np.zeros((11, 2))
    voltages[1:, 0] = [8.7, 8.7, 4, 4, 4, 4, 4, 4, 4, -4]
    voltages[1:, 1] = 1.0
    command = np.zeros((11, 2))
    command[1:, 0] = [0.1, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    in_domain = np.ones(11, bool)
    in_domain[2] = False
    return types.SimpleNamespace(
        time=np.arange(11.0),
        position_error=d,
        error=error,
        voltages=voltages,
        command=command,
        in_domain=in_domain,
        dt=1.0,
        supply_voltage_v=8.7,
    )


def test_metrics_of_a_hand_made_record():
    m = tracking_metrics(hand_record())
    d = hand_record().position_error[1:]
    assert m["rms_position_error_m"] == pytest.approx(np.sqrt(np.mean(d**2)))
    assert m["iae_position_error_m_s"] == pytest.approx(d.sum())
    assert m["final_position_error_m"] == 0.003
    # samples in (t_end - 5 s, t_end]: five samples of 1 s each
    assert m["mean_position_error_last_5s_m"] == pytest.approx(np.mean([0.012, 0.009, 0.005, 0.004, 0.003]))
    assert m["settling_time_2cm_s"] == 6.0  # 0.03 at t = 5 is the last value above 2 cm
    assert m["settling_time_1cm_s"] == 7.0  # 0.012 at t = 6
    assert m["rms_heading_error_rad"] == pytest.approx(0.1)
    assert m["control_effort_right_v2s"] == pytest.approx(2 * 8.7**2 + 8 * 16)
    assert m["control_effort_left_v2s"] == pytest.approx(10.0)
    assert m["chattering_voltage_v"] == pytest.approx(4.7 + 8.0)
    assert m["chattering_linear_command_m_per_s"] == pytest.approx(0.2)
    assert m["voltage_saturation_time_s"] == 2.0
    assert m["time_outside_domain_s"] == 1.0


def test_settling_time_edge_cases():
    t = np.arange(4.0)
    assert settling_time(t, np.array([0.0, 0.0, 0.0, 0.0]), 0.01) == 0.0
    assert settling_time(t, np.array([0.0, 0.0, 0.0, 0.5]), 0.01) is None
    assert total_variation(np.array([0.0, 1.0, -1.0])) == 3.0
