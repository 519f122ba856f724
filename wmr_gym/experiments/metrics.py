"""Tracking and control-quality metrics of one episode, from its record (``rollouts.EpisodeRecord``).

Conventions: sample 0 is the state at reset, samples 1..N the states after each control step of length dt.
Averages (RMS, means) run over samples 1..N; integrals are rectangle sums over steps 1..N times dt. Every key
carries its unit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

SETTLING_THRESHOLDS_M = (0.02, 0.01)


def settling_time(time_s: np.ndarray, value: np.ndarray, threshold: float) -> float | None:
    """The time after which ``value`` stays below ``threshold`` to the end of the record; None if it ends above.

    If the value is below the threshold from the first sample on, the settling time is that sample's time.
    """
    above = np.flatnonzero(np.asarray(value) >= threshold)
    if above.size == 0:
        return float(time_s[0])
    last = above[-1]
    if last == len(value) - 1:
        return None
    return float(time_s[last + 1])


def total_variation(signal: np.ndarray) -> float:
    """Sum of |x_(k+1) - x_k| along axis 0, summed over any other axes: a measure of chattering."""
    return float(np.abs(np.diff(np.asarray(signal, dtype=np.float64), axis=0)).sum())


def tracking_metrics(record: Any, supply_voltage_v: float | None = None, final_window_s: float = 5.0) -> dict:
    """All the metrics of an episode record, as a flat dict of floats (None where undefined).

    ``record`` needs: time (N+1,), position_error (N+1,), error (N+1, 3), voltages (N+1, 2), command (N+1, 2),
    in_domain (N+1,), and dt. ``supply_voltage_v`` (default: record.supply_voltage_v) sets what counts as
    voltage saturation: |u| within 0.1 % of it.
    """
    t = np.asarray(record.time, dtype=np.float64)
    dt = float(record.dt)
    d = np.asarray(record.position_error, dtype=np.float64)
    heading = np.asarray(record.error, dtype=np.float64)[:, 2]
    u = np.asarray(record.voltages, dtype=np.float64)
    cmd = np.asarray(record.command, dtype=np.float64)
    steps = slice(1, None)
    supply = float(record.supply_voltage_v if supply_voltage_v is None else supply_voltage_v)
    window = t > t[-1] - final_window_s
    metrics: dict[str, float | None] = {
        "duration_s": float(t[-1] - t[0]),
        "rms_position_error_m": float(np.sqrt(np.mean(d[steps] ** 2))),
        "iae_position_error_m_s": float(np.sum(d[steps]) * dt),
        "final_position_error_m": float(d[-1]),
        "mean_position_error_last_5s_m": float(np.mean(d[window])),
        "rms_heading_error_rad": float(np.sqrt(np.mean(heading[steps] ** 2))),
        "control_effort_right_v2s": float(np.sum(u[steps, 0] ** 2) * dt),
        "control_effort_left_v2s": float(np.sum(u[steps, 1] ** 2) * dt),
        "chattering_voltage_v": total_variation(u[steps]),
        "chattering_linear_command_m_per_s": total_variation(cmd[steps, 0]),
        "chattering_angular_command_rad_per_s": total_variation(cmd[steps, 1]),
        "voltage_saturation_time_s": float(np.sum(np.any(np.abs(u[steps]) >= 0.999 * supply, axis=1)) * dt),
        "time_outside_domain_s": float(np.sum(~np.asarray(record.in_domain, dtype=bool)[steps]) * dt),
    }
    for threshold in SETTLING_THRESHOLDS_M:
        metrics[f"settling_time_{round(threshold * 100)}cm_s"] = settling_time(t, d, threshold)
    active = getattr(record, "extra", {}).get("fallback_active")
    if active is not None:  # a supervised policy (wmr_gym.rl.supervisor): its takeovers and time under the fallback
        active = np.asarray(active, dtype=bool)
        metrics["interventions"] = float(np.sum(active[1:] & ~active[:-1]))
        metrics["time_under_fallback_s"] = float(np.sum(active[steps]) * dt)
    if final_window_s != 5.0:
        metrics[f"mean_position_error_last_{final_window_s:g}s_m"] = metrics.pop("mean_position_error_last_5s_m")
    return metrics
