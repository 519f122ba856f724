"""The safety supervisor in the C export: the firmware step runs ``wmr_gym.rl.supervisor``'s monitor on the
position error of (10) and calls the fallback law instead of the policy while it is tripped.

The monitor is the same arithmetic as the Python one (a ring of the last position errors, the trip and release
bounds, the hold that grows with every takeover, the shadow actions' agreement with the fallback, the lock-out), in
float32 on squared distances where a bound is compared and on the distance itself where growth is measured; the
fallback is the SMC or Kanayama law with its own gains, written as ``fallback_act`` beside the policy's own laws.
The policy's action is checked with ``isfinite`` before it can reach the limiter: a non-finite one trips the
monitor, as in Python.
"""

from __future__ import annotations

from typing import Any

from wmr_gym.export.c_float import ARCTAN_C, KANAYAMA_C, SMC_C
from wmr_gym.export.common import classical_kind, float_literal, law_constants
from wmr_gym.rl.supervisor import MAX_HOLD_STEPS

STATE_FIELDS = """    int fallback_active;    /* the supervisor: 1 while the fallback law drives */
    int fallback_held;      /* control periods under the fallback since its last takeover */
    int monitor_seen;       /* control periods the monitor has seen this episode */
    int fallback_hold;      /* control periods the current takeover must hold (Monitor.hold_steps) */
    int takeovers;          /* takeovers this episode */
    int agreed;             /* consecutive periods the policy's shadow action agreed with the fallback's */
    float error_ring[{window}]; /* the last position errors, m */
"""


def supervise_c(header: str, source: str, supervised: Any) -> tuple[str, str]:
    """(header, source) of an exported policy, with ``supervised``'s monitor and fallback put into its firmware
    step (``wmr_controller_step``) and state; ``wmr_policy_act`` stays the unsupervised policy."""
    monitor = supervised.monitor
    kind = classical_kind(supervised.fallback)
    law = SMC_C if kind == "smc" else KANAYAMA_C
    prefix = "SMC_" if kind == "smc" else "KAN_"
    fallback = law.replace(f"{kind}_act", "fallback_act").replace(prefix, "FB_")
    if kind == "smc" and "static float arctan(" not in source:
        fallback = ARCTAN_C + fallback
    constants = {f"FB_{name}": value for name, value in law_constants(supervised.fallback.controller).items()}
    constants |= {
        "TRIP2": monitor.trip_position_m**2, "WATCH2": monitor.watch_position_m**2,
        "TRIP_GROWTH": monitor.trip_growth_m, "RELEASE2": monitor.release_position_m**2,
        "AGREEMENT_TOLERANCE": monitor.agreement_tolerance,
        "PROBATION2": min(monitor.probation_position_m, monitor.trip_position_m) ** 2,
    }  # fmt: skip
    defines = "\n".join(f"#define {name} {float_literal(value)}" for name, value in constants.items())
    whole_numbers = {"GROWTH_WINDOW": monitor.growth_window_steps, "MIN_FALLBACK": monitor.min_fallback_steps,
                     "HOLD_GROWTH": monitor.hold_growth, "MAX_HOLD": MAX_HOLD_STEPS,
                     "AGREEMENT_STEPS": monitor.agreement_steps, "LOCKOUT_TAKEOVERS": monitor.lockout_takeovers}
    defines += "".join(f"\n#define {name} {value}" for name, value in whole_numbers.items())
    monitor_c = """/* the supervisor's monitor (wmr_gym.rl.supervisor.Monitor) on the position error, whether the
   policy's action is malformed and whether it agreed with the fallback's: 1 if the fallback drives */
static int monitor_step(wmr_state *s, const float *obs, int malformed, int agreeing)
{
    float e2 = obs[0] * obs[0] + obs[1] * obs[1], e = sqrtf(e2);
    int slot = s->monitor_seen % GROWTH_WINDOW, i, trip, locked, release;
    if (s->monitor_seen == 0) /* until the window fills, growth is counted from the start */
        for (i = 0; i < GROWTH_WINDOW; ++i) s->error_ring[i] = e;
    s->agreed = (s->fallback_active && agreeing && !malformed) ? s->agreed + 1 : 0;
    trip = !s->fallback_active
           && (lessf(s->takeovers > 0 ? PROBATION2 : TRIP2, e2)
               || (lessf(WATCH2, e2) && lessf(TRIP_GROWTH, e - s->error_ring[slot])) || malformed);
    locked = LOCKOUT_TAKEOVERS > 0 && s->takeovers >= LOCKOUT_TAKEOVERS;
    release = s->fallback_active && !locked && s->fallback_held >= s->fallback_hold && lessf(e2, RELEASE2)
              && s->agreed >= AGREEMENT_STEPS;
    if (release)
        s->fallback_active = 0;
    s->error_ring[slot] = e;
    s->monitor_seen += 1;
    if (trip) {
        s->fallback_active = 1;
        s->fallback_held = 0;
        s->agreed = 0;
        s->takeovers += 1; /* the hold grows with every takeover: MIN_FALLBACK * HOLD_GROWTH^(takeovers - 1) */
        s->fallback_hold = s->takeovers == 1 ? MIN_FALLBACK
                           : (s->fallback_hold > MAX_HOLD / HOLD_GROWTH ? MAX_HOLD : s->fallback_hold * HOLD_GROWTH);
    } else if (s->fallback_active) {
        s->fallback_held = malformed ? 0 : s->fallback_held + 1;
    }
    return s->fallback_active;
}

/* the policy's action, or the fallback's where the monitor says so; the policy acts every period (its shadow action
   decides the hand-back), and a non-finite action never reaches the limiter */
static void supervised_act(wmr_state *s, const float *obs, float *action)
{
    float fallback[2];
    int driven = s->fallback_active, agreeing = 0;
    int malformed = !(isfinite(action[0]) && isfinite(action[1]));
    if (driven) {
        fallback_act(obs, fallback);
        agreeing = !malformed && !lessf(AGREEMENT_TOLERANCE, fabsf(action[0] - fallback[0]))
                   && !lessf(AGREEMENT_TOLERANCE, fabsf(action[1] - fallback[1]));
    }
    if (monitor_step(s, obs, malformed, agreeing)) {
        if (!driven) fallback_act(obs, fallback);
        action[0] = fallback[0];
        action[1] = fallback[1];
    }
}

"""
    call = "    wmr_policy_act(obs, action);\n"
    if call not in source or "void wmr_controller_reset(wmr_state *s)\n{\n" not in source:
        raise ValueError("cannot supervise this export: its firmware step has no policy call to guard")
    source = source.replace(
        call, "    wmr_policy_act(obs, action);\n    supervised_act(s, obs, action);\n"
    )
    source = source.replace(
        "void wmr_controller_reset(wmr_state *s)\n{\n",
        "void wmr_controller_reset(wmr_state *s)\n{\n"
        "    s->fallback_active = s->fallback_held = s->monitor_seen = 0;\n"
        "    s->fallback_hold = s->takeovers = s->agreed = 0;\n",
    )
    source = source.replace(
        "\n/* the inverse of (8) with steering priority",
        f"\n{defines}\n\n{fallback}{monitor_c}/* the inverse of (8) with steering priority",
        1,
    )
    header = header.replace(
        "    int started;", STATE_FIELDS.format(window=monitor.growth_window_steps) + "    int started;", 1
    )
    header = header.replace("#define WMR_OBS_DIM", "#define WMR_SUPERVISED 1\n#define WMR_OBS_DIM", 1)
    return header, source
