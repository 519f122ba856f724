"""The comparison's test set, fixed before any result was seen and never trained or tuned on.

Training draws random references from env seeds below 1000 and validation uses env seeds 20000-20007; episode k
of a test cell has env seed ``1000 + k`` for every policy, so each meets the same robot, reference and start.

  references   held out: circle (the paper's), line, figure8, sinusoid; in distribution: random (unseen seeds);
               out of distribution: circle_reverse and random_reverse (driving backwards, never trained),
               random_fast (|v_r| 0.32-0.36 m/s, above every training draw), circle_tight (a 10 cm radius at
               w_r = 1.5 rad/s; training draws |w_r| <= 1 rad/s)
  transient    every reference from random starts, 20 s, under the presets none and randomized, and hardware on
               the held-out and in-distribution references: RMS error, IAE, settling time
  steady state every reference from "near" starts (1 mm to 30 cm off, log-uniform), 10 s, nominal robot: the mean
               error over the last 5 s
  paper        the paper's scenario (circle, paper start), nominal and hardware
"""

from __future__ import annotations

from dataclasses import dataclass

from wmr_gym.envs.splits import TEST_SEED

SCORE_REFERENCE = "smc"  # the normalised scores' reference: the paper's gains


# name -> (env id, keyword arguments)
TEST_REFERENCES: dict[str, tuple[str, dict]] = {
    "circle": ("WMRTrack-v0", {}),
    "line": ("WMRTrackLine-v0", {}),
    "figure8": ("WMRTrackFigure8-v0", {}),
    "sinusoid": ("WMRTrackSinusoid-v0", {}),
    "random": ("WMRTrackRandom-v0", {}),
    "circle_reverse": ("WMRTrackReverse-v0", {}),
    "random_reverse": ("WMRTrackRandom-v0", {"reference": "random_reverse"}),
    "random_fast": ("WMRTrackRandom-v0", {"reference": "random_fast"}),
    "circle_tight": ("WMRTrack-v0", {"reference": "circle_tight"}),
}


HELD_OUT = ("circle", "line", "figure8", "sinusoid")


IN_DISTRIBUTION = ("random",)


OUT_OF_DISTRIBUTION = ("circle_reverse", "random_reverse", "random_fast", "circle_tight")


HEADLINE = (
    "rms_position_error_m",
    "iae_position_error_m_s",
    "settling_time_2cm_s",
    "mean_position_error_last_5s_m",
    "chattering_voltage_v",
)


BASE_SEED = TEST_SEED


@dataclass(frozen=True)
class Cell:
    """One scenario of the test set: a reference, a disturbance preset, a start and a duration."""

    kind: str  # "transient", "steady" or "paper"
    reference: str
    preset: str
    start: str
    seconds: float

    @property
    def label(self) -> str:
        return f"{self.reference}/{self.preset}/{self.start}"


def scenario_cells(max_seconds: float | None = None) -> list[Cell]:
    cells = [Cell("paper", "circle", preset, "paper", 20.0) for preset in ("none", "hardware")]
    for reference in TEST_REFERENCES:
        presets = ("none", "hardware", "randomized") if reference not in OUT_OF_DISTRIBUTION else ("none", "randomized")
        cells += [Cell("transient", reference, preset, "random", 20.0) for preset in presets]
    cells += [Cell("steady", reference, "none", "near", 10.0) for reference in TEST_REFERENCES]
    if max_seconds is not None:  # short smoke runs
        cells = [Cell(c.kind, c.reference, c.preset, c.start, min(c.seconds, max_seconds)) for c in cells]
    return cells


def groups():
    """The table's scenario groups: (label, the cells' kind, the references it pools, the preset or None)."""
    yield "paper scenario (circle, paper start, nominal)", "paper", ("circle",), "none"
    yield "paper scenario on the hardware preset", "paper", ("circle",), "hardware"
    for preset in ("none", "hardware", "randomized"):
        yield f"held-out references, {preset}", "transient", HELD_OUT, preset
    for preset in ("none", "hardware", "randomized"):
        yield f"random references (test seeds), {preset}", "transient", IN_DISTRIBUTION, preset
    for preset in ("none", "randomized"):
        yield f"out of distribution, {preset}", "transient", OUT_OF_DISTRIBUTION, preset
    yield "steady state (near starts), held-out and random references", "steady", HELD_OUT + IN_DISTRIBUTION, "none"
    yield "steady state (near starts), out of distribution", "steady", OUT_OF_DISTRIBUTION, "none"
