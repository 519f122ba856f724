"""Disturbances: how the simulated robot differs from the nominal one its controllers know.

The command stage and every controller use the nominal ``RobotParams`` (r, R, the motor model, the supply); the
plant, the sensors and the environment use these. Most act in the input channel of the kinematic model (14):
the matched uncertainty the sliding-mode controller is claimed to reject (Remark 5.1, docs/paper.md).

Presets (``disturbance=`` at ``gym.make``): ``"none"`` (the default), ``"hardware"`` (what the paper's robot
plausibly had) and ``"randomized"`` (every episode draws every field from ``RANDOMIZED_RANGES`` with the env's
``np_random``: domain randomisation). Explicit fields override a preset, and are then not drawn:
``gym.make("WMRTrack-v0", disturbance="randomized", friction_scale=0.1)``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from wmr_gym.model.checks import pair, real, whole

POSE_SOURCES = ("ground_truth", "odometry")


@dataclass(frozen=True)
class Disturbances:
    """Deviations of the plant from the nominal robot. Pairs are (right, left).

    Motors (28):
        motor_gain_scale: factors on the static gain b/a of each motor.
        motor_time_constant_scale: factors on the time constant 1/a (65 ms nominal).
        supply_voltage_scale: the battery delivers this fraction of the voltage the PI loop asks for (sag).
    Geometry and mass:
        wheel_radius_scale: the wheels' true radii over the nominal r.
        wheel_separation_scale: the true R over the nominal.
        payload_mass_kg, payload_inertia_kgm2 (about the payload's own centre), payload_offset_m (forward, left of
            the axle midpoint): an extra mass; the combined centre of mass and inertia follow (parallel axes).
        friction_scale: factor on the tyre-floor friction coefficient (skidding when small).
    Sensors:
        encoder_counts_per_rev: wheel encoders (Table 1 implies about 3,200); 0 is an ideal, continuous angle.
            With an encoder the PI loops see the speed from the counts of the last period.
        gyro_noise_std_rad_per_s, gyro_bias_rad_per_s: white noise (per sample) and bias of the yaw-rate gyro.
        pose_source: "ground_truth" or "odometry" (the robot's estimate from encoders and gyro; the observation
            then uses it, and info reports both).
    Environment:
        actuation_delay_steps: the body command reaches the motors this many control periods late.
        push_rate_per_s, push_impulse_n_s: random pushes on the chassis, a Poisson process of this rate, each an
            impulse of this size in a uniformly random direction at the centre of mass.

    Ranges: the per-wheel factors and wheel_separation_scale in [0.1, 10] (one number stands for both wheels);
    the rest as ``DISTURBANCE_RANGES``; payload_offset_m within +-0.5 m; encoder_counts_per_rev up to 10^7;
    actuation_delay_steps up to 100 (1 s). Values outside, and values that are not numbers, are refused.
    """

    motor_gain_scale: tuple[float, float] = (1.0, 1.0)
    motor_time_constant_scale: tuple[float, float] = (1.0, 1.0)
    supply_voltage_scale: float = 1.0
    wheel_radius_scale: tuple[float, float] = (1.0, 1.0)
    wheel_separation_scale: float = 1.0
    payload_mass_kg: float = 0.0
    payload_inertia_kgm2: float = 0.0
    payload_offset_m: tuple[float, float] = (0.0, 0.0)
    friction_scale: float = 1.0
    encoder_counts_per_rev: int = 0
    gyro_noise_std_rad_per_s: float = 0.0
    gyro_bias_rad_per_s: float = 0.0
    pose_source: str = "ground_truth"
    actuation_delay_steps: int = 0
    push_rate_per_s: float = 0.0
    push_impulse_n_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("motor_gain_scale", "motor_time_constant_scale", "wheel_radius_scale"):
            object.__setattr__(self, name, pair(name, getattr(self, name), *SCALE_RANGE))  # one number: both
        for name, (low, high) in DISTURBANCE_RANGES.items():
            object.__setattr__(self, name, real(name, getattr(self, name), low, high, low_open=name in _OPEN))
        offset = pair("payload_offset_m", self.payload_offset_m, -0.5, 0.5, unit="m",
                      meaning="(forward, left) in m", scalar_for_both=False)  # fmt: skip
        object.__setattr__(self, "payload_offset_m", offset)
        for name, high in (("encoder_counts_per_rev", 10**7), ("actuation_delay_steps", MAX_DELAY_STEPS)):
            object.__setattr__(self, name, whole(name, getattr(self, name), 0, high))
        if not isinstance(self.pose_source, str) or self.pose_source not in POSE_SOURCES:
            raise ValueError(f"pose_source must be one of {POSE_SOURCES}, got {self.pose_source!r}")


SCALE_RANGE = (0.1, 10.0)  # factors on nominal values: a tenth to ten times
MAX_DELAY_STEPS = 100  # 1 s at 100 Hz
DISTURBANCE_RANGES: dict[str, tuple[float, float]] = {
    "supply_voltage_scale": (0.0, 2.0),
    "wheel_separation_scale": SCALE_RANGE,
    "payload_mass_kg": (0.0, 100.0),
    "payload_inertia_kgm2": (0.0, 100.0),
    "friction_scale": (0.0, 10.0),
    "gyro_noise_std_rad_per_s": (0.0, 10.0),
    "gyro_bias_rad_per_s": (-10.0, 10.0),
    "push_rate_per_s": (0.0, 1000.0),
    "push_impulse_n_s": (0.0, 100.0),
}
_OPEN = ("supply_voltage_scale",)  # (0, high]


DISTURBANCE_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Disturbances))

# What the paper's robot plausibly had: motors that differ slightly (Remark 5.1), wheels a little unequal,
# Table 1's encoders, a MEMS rate gyro, and odometry as its only pose.
HARDWARE = Disturbances(
    motor_gain_scale=(1.0, 0.93),
    motor_time_constant_scale=(1.0, 1.08),
    wheel_radius_scale=(1.0, 0.99),
    encoder_counts_per_rev=3200,
    gyro_noise_std_rad_per_s=0.005,
    gyro_bias_rad_per_s=0.002,
    pose_source="odometry",
)

# Ranges of the randomized preset: (low, high) drawn uniformly, per wheel where the field is a pair.
RANDOMIZED_RANGES: dict[str, Any] = {
    "motor_gain_scale": (0.85, 1.15),
    "motor_time_constant_scale": (0.8, 1.25),
    "supply_voltage_scale": (0.85, 1.0),
    "wheel_radius_scale": (0.97, 1.03),
    "wheel_separation_scale": (0.95, 1.05),
    "payload_mass_kg": (0.0, 0.3),
    "payload_inertia_kgm2": (0.0, 3e-4),
    "payload_offset_m": (-0.02, 0.02),
    "friction_scale": (0.5, 1.2),
    "encoder_counts_per_rev": (3200, 3200),
    "gyro_noise_std_rad_per_s": (0.0, 0.01),
    "gyro_bias_rad_per_s": (-0.003, 0.003),
    "actuation_delay_steps": (0, 1),
    "push_rate_per_s": (0.0, 0.1),
    "push_impulse_n_s": (0.0, 0.05),
}
PRESETS = ("none", "hardware", "randomized")


def check_disturbance_names(overrides: dict[str, Any]) -> None:
    unknown = sorted(set(overrides) - set(DISTURBANCE_NAMES))
    if unknown:
        raise ValueError(f"unknown disturbance(s) {', '.join(unknown)}; allowed: {', '.join(DISTURBANCE_NAMES)}")


def draw_randomized(np_random: np.random.Generator, fixed: dict[str, Any] | None = None) -> Disturbances:
    """One robot of the randomized preset; fields in ``fixed`` are taken as given, the rest drawn."""
    fixed = fixed or {}
    values: dict[str, Any] = {}
    for name, (low, high) in RANDOMIZED_RANGES.items():
        if name in fixed:
            continue
        if name in ("encoder_counts_per_rev", "actuation_delay_steps"):
            values[name] = int(np_random.integers(low, high + 1))
        elif name in ("motor_gain_scale", "motor_time_constant_scale", "wheel_radius_scale", "payload_offset_m"):
            values[name] = tuple(float(x) for x in np_random.uniform(low, high, 2))
        else:
            values[name] = float(np_random.uniform(low, high))
    values.update(fixed)
    return Disturbances(**values)


class DisturbanceModel:
    """A preset plus explicit overrides; ``draw(np_random)`` gives the episode's Disturbances."""

    def __init__(self, preset: str | Disturbances = "none", **overrides: Any) -> None:
        check_disturbance_names(overrides)
        if isinstance(preset, Disturbances):
            self.preset, base = "custom", preset
        elif preset in PRESETS:
            self.preset, base = preset, HARDWARE if preset == "hardware" else Disturbances()
        else:
            raise ValueError(f"disturbance must be one of {PRESETS} or a Disturbances, got {preset!r}")
        self.overrides = dict(overrides)
        # validate now: a bad override fails at gym.make, not at the first reset
        self.fixed = dataclasses.replace(base, **overrides)
        if self.preset == "randomized":
            draw_randomized(np.random.default_rng(0), self.overrides)

    @property
    def randomized(self) -> bool:
        return self.preset == "randomized"

    def draw(self, np_random: np.random.Generator) -> Disturbances:
        return draw_randomized(np_random, self.overrides) if self.randomized else self.fixed
