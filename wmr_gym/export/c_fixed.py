"""The classical controllers' C export in fixed-point arithmetic, for microcontrollers without an FPU.

    python -m wmr_gym.export smc --fixed-point --out build/smc_q

On the paper's Cortex-M3 (no FPU) every float32 addition or multiplication is a soft-float library call of 40 to 70
instructions, and they are four fifths of the float export's control step. Here the SMC (21)/(27) or the Kanayama
law, the error transform (10), the command limiter and the PI loops (29) run on 32-bit integers with 64-bit
products (one ``smull`` each on the Cortex-M3); the interface is the float export's (``wmr_policy_act``,
``wmr_controller_step``, ``wmr_controller_reset``), its floats converted on the way in and out by bit manipulation,
not by library calls. The formats:

* Q24 (value * 2^24 in an int32, range +-128, resolution 6e-8) for lengths in m, speeds, gains and voltages;
* binary angles (2^32 is a turn, so wrapping is the integer overflow) for headings: theta_e = theta_r - theta
  needs no floor or fmod;
* Q30 for sine and cosine (Cephes' minimax polynomials on [0, pi/4] after the octant fold);
* Q28 for the PI integrals in rev (an increment e * dt is 1e-4 of the error: Q24 would round it away);
* the arctangent of y_e by CORDIC in Q28 (28 shift-and-add iterations, no division).

Two float subtractions stay (x_r - x and y_r - y): they keep float32's resolution of positions far from the origin;
w = numerator / denominator is one 64-bit integer division (a libgcc call on the Cortex-M3, whose divider is 32-bit);
the differences then must lie within +-128 m (they saturate beyond, where the robot is lost anyway). Right shifts of
negative integers are assumed arithmetic, as gcc and clang do on every target. The export checks that each gain
fits its format and refuses it otherwise.
"""

from __future__ import annotations

import math
from typing import Any

from wmr_gym.controllers.registry import REGISTRY, controller_names
from wmr_gym.export.common import API_DECLARATIONS, classical_kind, command_and_pi_constants, law_constants, reset_c
from wmr_gym.model.params import RobotParams
from wmr_gym.rl.policies import ClassicalPolicy


def _q(value: float, name: str, frac: int = 24) -> str:
    """A fixed-point constant as a C literal; ValueError when it does not fit an int32."""
    scaled = round(float(value) * (1 << frac))
    if not -(2**31) < scaled < 2**31:
        bound = 2 ** (31 - frac)
        raise ValueError(f"{name} = {value} does not fit the fixed-point format Q{frac} (|{name}| < {bound})")
    return f"{scaled}"


CORDIC_ITERATIONS = 28
SIN_COEFFICIENTS = (-1.9515295891e-4, 8.3321608736e-3, -1.6666654611e-1)  # Cephes sinf, in z = x^2
COS_COEFFICIENTS = (2.443315711809948e-5, -1.388731625493765e-3, 4.166664568298827e-2)  # Cephes cosf


def generate_fixed_c(policy: Any, params: RobotParams | None = None, lost_distance_m: float = 1.0) -> tuple[str, str]:
    """(header, source) of the fixed-point export of a ClassicalPolicy ("smc", "kanayama", or their tuned gains)."""
    if not isinstance(policy, ClassicalPolicy):
        raise ValueError(
            "--fixed-point exports the classical laws (the SMC and Kanayama, paper or tuned gains) and trained SB3 "
            f"runs, not {getattr(policy, 'name', policy)!r}"
        )
    p = params or RobotParams()
    kind = classical_kind(policy)
    if policy.entry is None or not policy.entry.fixed_point:
        names = [name for name in controller_names() if REGISTRY[name].fixed_point]
        raise ValueError(f"cannot export the {policy.name} controller in fixed point: its registry entry brings no "
                         f"fixed-point C (fixed_point=False); the fixed-point export has {names}")  # fmt: skip
    # a law that reads the reference 0.2 s ahead: the observation's reference_ahead entries and ref[5], ref[6]
    ahead = getattr(policy, "ahead", None)
    v_obs, v_ref, obs_dim = (3, 3, 5) if ahead is None else (ahead, 5, 7)
    constants = {
        **command_and_pi_constants(p, lost_distance_m),
        "HALF_TRACK_OVER_R": p.wheel_separation_m / (2.0 * p.wheel_radius_m), "INV_R": 1.0 / p.wheel_radius_m,
        **law_constants(policy.controller),
    }
    defines = "\n".join(f"#define {name}_Q {_q(value, name)}" for name, value in constants.items())
    dt_q32 = round(p.control_dt_s * 2**32)
    S = [round(k * 2**30) for k in SIN_COEFFICIENTS]  # noqa: N806 (the template's names)
    C = [round(k * 2**30) for k in COS_COEFFICIENTS]  # noqa: N806
    atan_table = ", ".join(str(round(math.atan(2.0**-i) * 2**28)) for i in range(CORDIC_ITERATIONS))
    law = SMC_Q if kind == "smc" else KANAYAMA_Q
    law = law.replace("@ITERATIONS@", str(CORDIC_ITERATIONS)).replace("@TABLE@", atan_table)
    header = f"""/* wmr_policy.h: the {kind} controller of wmr-gym in fixed point (wmr_gym.export --fixed-point). */
#ifndef WMR_POLICY_H
#define WMR_POLICY_H

#include <stdint.h>

#define WMR_OBS_DIM {obs_dim}
#define WMR_REF_DIM {obs_dim}
#define WMR_POLICY_{kind.upper()} 1
#define WMR_FIXED_POINT 1

/* What the firmware keeps between control periods (zero it with wmr_controller_reset). The layout of the float
   export's wmr_state; the PI integrals are Q28 integers here, and the other fields are unused by this law. */
typedef struct {{
    int32_t pi_integral_q28[2]; /* (right, left), rev * 2^28: the PI loops (29) */
    float last_action[2];
    float error_integral[2];
    int started;
}} wmr_state;

{API_DECLARATIONS}
#endif
"""
    source = f"""/* wmr_policy.c: exported by python -m wmr_gym.export --fixed-point. Integer arithmetic, no libm: what
   calls the compiler's runtime (libgcc) is the two float subtractions and the one 64-bit division. */
#include <stdint.h>
#include "wmr_policy.h"

/* Q24 constants (value * 2^24) */
{defines}
#define ONE_Q (1 << 24)
#define DT_Q32 {dt_q32} /* the control period, s * 2^32 */
#define HALF_PI_Q31 {round(math.pi / 2 * 2**31)}u /* pi / 2 * 2^31: binary angle to Q30 radians */
#define TWO_PI_Q29 {round(2 * math.pi * 2**29)}LL /* 2 pi * 2^29: binary angle to Q24 radians, with a shift of 37 */
#define TURN_Q2 {round(2**32 / (2 * math.pi) * 4)}u /* 2^32 / (2 pi) * 2^2: radians to binary angle */


typedef union {{
    float f;
    uint32_t u;
}} float_bits;

/* products rounded to nearest (a truncating shift is biased by half a unit, and the PI integral sums the bias) */
#define ROUND_SHIFT(x, n) (((x) + ((int64_t)1 << ((n) - 1))) >> (n))
static int32_t mul_q(int32_t a, int32_t b) {{ return (int32_t)ROUND_SHIFT((int64_t)a * b, 24); }}
static int32_t clamp_q(int64_t x, int32_t lo, int32_t hi) {{ return x < lo ? lo : (x > hi ? hi : (int32_t)x); }}

/* x * 2^24 rounded to nearest, saturated to int32 (NaN to 0) */
static int32_t float_to_q24(float x)
{{
    float_bits b;
    int32_t e, shift;
    uint32_t m, r;
    b.f = x;
    e = (int32_t)((b.u >> 23) & 0xffu);
    if (e == 0xff && (b.u & 0x7fffffu)) return 0;
    m = (b.u & 0x7fffffu) | 0x800000u;
    shift = e - 127 - 23 + 24; /* x * 2^24 = m * 2^shift */
    if (e == 0 || shift < -25) return 0;
    if (shift >= 8) r = 0x7fffffffu; /* beyond +-128 */
    else if (shift >= 0) r = m << shift;
    else r = (m + (1u << (-shift - 1))) >> -shift;
    return (b.u >> 31) ? -(int32_t)r : (int32_t)r;
}}

/* q * 2^-24 as the nearest float */
static float q24_to_float(int32_t q)
{{
    float_bits b;
    uint32_t m = q < 0 ? (uint32_t)0 - (uint32_t)q : (uint32_t)q, mantissa;
    int32_t lz, exponent;
    if (m == 0) return 0.0f;
    lz = __builtin_clz(m);
    m <<= lz; /* the leading one at bit 31 */
    mantissa = m >> 8;
    exponent = 31 - lz - 24 + 127;
    if (m & 0x80u) {{
        if (++mantissa == 0x1000000u) {{
            mantissa >>= 1;
            ++exponent;
        }}
    }}
    b.u = (q < 0 ? 0x80000000u : 0u) | ((uint32_t)exponent << 23) | (mantissa & 0x7fffffu);
    return b.f;
}}

/* radians to a binary angle (2^32 a turn), exactly modulo the turn for any float heading */
static uint32_t float_to_angle(float x)
{{
    float_bits b;
    uint64_t product;
    int32_t shift;
    uint32_t angle;
    b.f = x;
    if (((b.u >> 23) & 0xffu) == 0 || ((b.u >> 23) & 0xffu) == 0xff) return 0;
    product = (uint64_t)((b.u & 0x7fffffu) | 0x800000u) * TURN_Q2; /* |x| * 2^32 / (2 pi) = product * 2^shift */
    shift = (int32_t)((b.u >> 23) & 0xffu) - 127 - 23 - 2;
    if (shift >= 32) angle = 0; /* a whole number of turns in float32 */
    else if (shift >= 0) angle = (uint32_t)(product << shift);
    else if (shift > -64) angle = (uint32_t)((product + ((uint64_t)1 << (-shift - 1))) >> -shift);
    else angle = 0;
    return (b.u >> 31) ? (uint32_t)0 - angle : angle;
}}

/* a binary angle as signed Q24 radians in [-pi, pi) */
static int32_t angle_to_q24(uint32_t angle) {{ return (int32_t)(((int64_t)(int32_t)angle * TWO_PI_Q29) >> 37); }}

/* sine and cosine (Q30) of a binary angle: the quadrant from the top two bits, the fold to [0, pi/4] exact */
static void sin_cos_q30(uint32_t angle, int32_t *s, int32_t *c)
{{
    uint32_t quadrant = angle >> 30, r = angle & 0x3fffffffu;
    int folded = r > 0x20000000u;
    int32_t x, z, ps, pc, sr, cr;
    if (folded) r = 0x40000000u - r; /* sin(pi/2 - r) = cos r */
    x = (int32_t)(((uint64_t)r * HALF_PI_Q31) >> 31); /* r in Q30 radians, at most pi/4 */
    z = (int32_t)(((int64_t)x * x) >> 30);
    /* Cephes sinf and cosf on [-pi/4, pi/4], Horner in Q30 */
    ps = (int32_t)(((int64_t)({S[0]}) * z) >> 30) + ({S[1]});
    ps = (int32_t)(((int64_t)ps * z) >> 30) + ({S[2]});
    ps = x + (int32_t)(((((int64_t)ps * z) >> 30) * x) >> 30);
    pc = (int32_t)(((int64_t)({C[0]}) * z) >> 30) + ({C[1]});
    pc = (int32_t)(((int64_t)pc * z) >> 30) + ({C[2]});
    pc = (int32_t)(((int64_t)pc * z) >> 30);
    pc = (int32_t)(((int64_t)pc * z) >> 30) - (z >> 1) + (1 << 30);
    sr = folded ? pc : ps;
    cr = folded ? ps : pc;
    switch (quadrant) {{
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
    }}
}}

{law}
void wmr_policy_act(const float *obs, float *action)
{{
    int32_t v, w;
    law_q(float_to_q24(obs[0]), float_to_q24(obs[1]), float_to_angle(obs[2]), float_to_q24(obs[2]),
          float_to_q24(obs[{v_obs}]), float_to_q24(obs[{v_obs + 1}]), &v, &w);
    action[0] = q24_to_float(clamp_q(ROUND_SHIFT((int64_t)v * INV_MAX_V_Q, 24), -ONE_Q, ONE_Q));
    action[1] = q24_to_float(clamp_q(ROUND_SHIFT((int64_t)w * INV_MAX_W_Q, 24), -ONE_Q, ONE_Q));
}}

/* (29) on the speed error in rev/s (Q24), backward rectangles, anti-windup by clamping; returns Q24 volts */
static int32_t pi_step_q(int32_t setpoint, int32_t measured, int32_t *integral_q28)
{{
    int32_t error = mul_q(setpoint - measured, INV_TWO_PI_Q);
    int32_t candidate = *integral_q28 + (int32_t)ROUND_SHIFT((int64_t)error * DT_Q32, 28); /* e dt */
    int64_t proportional = ROUND_SHIFT((int64_t)KP_Q * error, 24);
    int64_t unclipped = proportional + ROUND_SHIFT((int64_t)KI_Q * candidate, 28);
    int64_t magnitude = unclipped < 0 ? -unclipped : unclipped;
    if (magnitude > SUPPLY_Q && ((error > 0 && unclipped > 0) || (error < 0 && unclipped < 0)))
        unclipped = proportional + ROUND_SHIFT((int64_t)KI_Q * *integral_q28, 28); /* winding up: the integral holds */
    else
        *integral_q28 = candidate;
    return clamp_q(unclipped, -SUPPLY_Q, SUPPLY_Q);
}}

{reset_c("pi_integral_q28", "0")}
void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[WMR_REF_DIM], const float wheel_speeds[2],
                         float voltages[2])
{{
    int32_t dx = float_to_q24(ref[0] - pose[0]), dy = float_to_q24(ref[1] - pose[1]);
    uint32_t heading = float_to_angle(pose[2]);
    uint32_t heading_error = float_to_angle(ref[2]) - heading; /* wrapped by the integer overflow */
    int32_t sn, c, xe, ye, v, w, half, headroom, mean;
    sin_cos_q30(heading, &sn, &c);
    xe = clamp_q(ROUND_SHIFT((int64_t)c * dx + (int64_t)sn * dy, 30), -POSITION_BOUND_Q, POSITION_BOUND_Q); /* (10) */
    ye = clamp_q(ROUND_SHIFT((int64_t)c * dy - (int64_t)sn * dx, 30), -POSITION_BOUND_Q, POSITION_BOUND_Q);
    law_q(xe, ye, heading_error, angle_to_q24(heading_error), float_to_q24(ref[{v_ref}]),
          float_to_q24(ref[{v_ref + 1}]), &v, &w);
    s->started = 1;
    /* the inverse of (8) with steering priority: the turn is kept whole, the speed gets the headroom left */
    half = clamp_q(ROUND_SHIFT((int64_t)w * HALF_TRACK_OVER_R_Q, 24), -SETPOINT_LIMIT_Q, SETPOINT_LIMIT_Q);
    headroom = SETPOINT_LIMIT_Q - (half < 0 ? -half : half);
    mean = clamp_q(ROUND_SHIFT((int64_t)v * INV_R_Q, 24), -headroom, headroom);
    voltages[0] = q24_to_float(pi_step_q(mean + half, float_to_q24(wheel_speeds[0]), &s->pi_integral_q28[0]));
    voltages[1] = q24_to_float(pi_step_q(mean - half, float_to_q24(wheel_speeds[1]), &s->pi_integral_q28[1]));
}}
"""
    return header, source


ARCTAN_Q = """#define CORDIC_ITERATIONS @ITERATIONS@
static const int32_t ATAN_Q28[CORDIC_ITERATIONS] = {@TABLE@};

/* atan(y) for Q24 y within +-2 (the observation's bound at the default lost distance; CORDIC converges for any
   |y| < 2^3), as Q24 radians: vectoring mode from (1, y) */
static int32_t arctan_q24(int32_t y24)
{
    int32_t x = 1 << 28, y = y24 << 4, z = 0, xs;
    int i;
    for (i = 0; i < CORDIC_ITERATIONS; ++i) {
        xs = x;
        if (y > 0) {
            x += y >> i;
            y -= xs >> i;
            z += ATAN_Q28[i];
        } else {
            x -= y >> i;
            y += xs >> i;
            z -= ATAN_Q28[i];
        }
    }
    return (z + 8) >> 4;
}

"""

SMC_Q = ARCTAN_Q + """/* (21) / (27) in closed form (docs/paper.md), the denominator kept off E's singular set (Remark
   4.2); the command (v, w) in Q24, each clipped to the robot's range as the action's clip to [-1, 1] does */
static void law_q(int32_t xe, int32_t ye, uint32_t te_angle, int32_t te, int32_t vr, int32_t wr, int32_t *v_out,
                  int32_t *w_out)
{
    int negative = vr < 0;
    int32_t atan_ye = arctan_q24(ye), sigma1, sat1, sat2, q, den, sin_te, cos_te, num;
    int64_t w, v;
    sigma1 = mul_q(C1_Q, te) + (negative ? -atan_ye : atan_ye);
    sat1 = INV_DELTA1_Q ? clamp_q(ROUND_SHIFT((int64_t)sigma1 * INV_DELTA1_Q, 24), -ONE_Q, ONE_Q)
                        : (sigma1 > 0 ? ONE_Q : (sigma1 < 0 ? -ONE_Q : 0));
    sat2 = INV_DELTA2_Q ? clamp_q(ROUND_SHIFT((int64_t)xe * INV_DELTA2_Q, 24), -ONE_Q, ONE_Q)
                        : (xe > 0 ? ONE_Q : (xe < 0 ? -ONE_Q : 0));
    q = ONE_Q + mul_q(ye, ye);
    den = mul_q(C1_Q, q) + (negative ? -xe : xe);
    if (den < MIN_DEN_Q) den = MIN_DEN_Q;
    sin_cos_q30(te_angle, &sin_te, &cos_te);
    num = (int32_t)ROUND_SHIFT((int64_t)vr * sin_te, 30);
    num = (negative ? -num : num) + mul_q(q, mul_q(C1_Q, wr) + mul_q(ETA1_Q, sat1));
    w = ((int64_t)num << 24) / den;
    v = ROUND_SHIFT((int64_t)vr * cos_te, 30) + ROUND_SHIFT(ye * w, 24) + mul_q(ETA2_Q, sat2);
    *v_out = clamp_q(v, -MAX_V_Q, MAX_V_Q);
    *w_out = clamp_q(w, -MAX_W_Q, MAX_W_Q);
}
"""

KANAYAMA_Q = """/* Kanayama et al. (1990), with |v_r| in the heading term; the command (v, w) in Q24, clipped to the
   range */
static void law_q(int32_t xe, int32_t ye, uint32_t te_angle, int32_t te, int32_t vr, int32_t wr, int32_t *v_out,
                  int32_t *w_out)
{
    int32_t sin_te, cos_te;
    int64_t v, w;
    (void)te;
    sin_cos_q30(te_angle, &sin_te, &cos_te);
    v = ROUND_SHIFT((int64_t)vr * cos_te, 30) + mul_q(KX_Q, xe);
    w = wr + ROUND_SHIFT((int64_t)mul_q(vr, KY_Q) * ye, 24)
        + ROUND_SHIFT((int64_t)mul_q(vr < 0 ? -vr : vr, KTHETA_Q) * sin_te, 30);
    *v_out = clamp_q(v, -MAX_V_Q, MAX_V_Q);
    *w_out = clamp_q(w, -MAX_W_Q, MAX_W_Q);
}
"""

__all__ = ["generate_fixed_c"]

