"""The safety supervisor in the C export: the firmware step runs ``wmr_gym.rl.supervisor``'s monitor on the
position error of (10) and calls the fallback law instead of the policy while it is tripped.

The monitor is the same arithmetic as the Python one (a ring of the last position errors, the trip and release
bounds, the minimum time under the fallback), in float32 on squared distances where a bound is compared and on the
distance itself where growth is measured; the fallback is the SMC or Kanayama law with its own gains, written as
``fallback_act`` beside the policy's own laws.
"""

from __future__ import annotations

from typing import Any

from wmr_gym.export.c_float import ARCTAN_C, KANAYAMA_C, SMC_C
from wmr_gym.export.common import classical_kind, float_literal, law_constants

STATE_FIELDS = """    int fallback_active;    /* the supervisor: 1 while the fallback law drives */
    int fallback_held;      /* control periods under the fallback since its last takeover */
    int monitor_seen;       /* control periods the monitor has seen this episode */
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
    }  # fmt: skip
    defines = "\n".join(f"#define {name} {float_literal(value)}" for name, value in constants.items())
    defines += (
        f"\n#define GROWTH_WINDOW {monitor.growth_window_steps}\n#define MIN_FALLBACK {monitor.min_fallback_steps}"
    )
    monitor_c = """/* the supervisor's monitor (wmr_gym.rl.supervisor.Monitor) on the position error: 1 if the fallback
   drives */
static int monitor_step(wmr_state *s, const float *obs)
{
    float e2 = obs[0] * obs[0] + obs[1] * obs[1], e = sqrtf(e2);
    int slot = s->monitor_seen % GROWTH_WINDOW, i, trip;
    if (s->monitor_seen == 0) /* until the window fills, growth is counted from the start */
        for (i = 0; i < GROWTH_WINDOW; ++i) s->error_ring[i] = e;
    trip = !s->fallback_active
           && (lessf(TRIP2, e2) || (lessf(WATCH2, e2) && lessf(TRIP_GROWTH, e - s->error_ring[slot])));
    if (s->fallback_active && s->fallback_held >= MIN_FALLBACK && lessf(e2, RELEASE2))
        s->fallback_active = 0;
    s->error_ring[slot] = e;
    s->monitor_seen += 1;
    if (trip) {
        s->fallback_active = 1;
        s->fallback_held = 0;
    } else if (s->fallback_active) {
        s->fallback_held += 1;
    }
    return s->fallback_active;
}

"""
    call = "    wmr_policy_act(obs, action);\n"
    if call not in source or "void wmr_controller_reset(wmr_state *s)\n{\n" not in source:
        raise ValueError("cannot supervise this export: its firmware step has no policy call to guard")
    source = source.replace(
        call, "    if (monitor_step(s, obs)) fallback_act(obs, action);\n    else wmr_policy_act(obs, action);\n"
    )
    source = source.replace(
        "void wmr_controller_reset(wmr_state *s)\n{\n",
        "void wmr_controller_reset(wmr_state *s)\n{\n"
        "    s->fallback_active = s->fallback_held = s->monitor_seen = 0;\n",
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
