/* wmr_policy.c: exported by python -m wmr_gym.export. No dynamic allocation; libm only. */
#include <math.h>
#include <stdint.h>
#include "wmr_policy.h"

#define WHEEL_RADIUS 0.0315000005f
#define WHEEL_SEPARATION 0.0900000036f
#define SETPOINT_LIMIT 12.2985353f
#define MAX_V 0.387403876f
#define MAX_W 8.60897541f
#define INV_MAX_V 2.58128548f
#define INV_MAX_W 0.116157845f
#define KP 6.96000004f
#define KI 17.9400005f
#define SUPPLY 8.69999981f
#define INV_TWO_PI 0.159154937f
#define POSITION_BOUND 2.0f
#define DT 0.00999999978f
#define PI_F 3.14159274f
#define TWO_PI_F 6.28318548f
#define INV_MAX_WHEEL_SPEED 0.0731794462f
#define WHEEL_SPEED_BOUND 1.5f
#define INTEGRAL_LIMIT 1.0f
#define INV_FINE_SCALE 200.0f
#define SMC_C1 0.600000024f
#define SMC_ETA1 1.20000005f
#define SMC_ETA2 0.100000001f
#define SMC_INV_DELTA1 20.0f
#define SMC_INV_DELTA2 100.0f
#define SMC_MIN_DEN 0.0599999987f
#define KAN_KX 1.0f
#define KAN_KY 16.0f
#define KAN_KTHETA 8.0f

static const int EXTRAS[] = {-1};
#define N_EXTRAS 0
#define TRACKS_ERROR_INTEGRAL 0

/* Comparisons without soft-float library calls (the Cortex-M3 has no FPU; each float compare would be one): for
   floats that are not NaN, the sign-magnitude bit patterns mapped to two's complement order like the values (-0
   and +0 equal). A NaN orders beyond every number, so a clamp maps it to one of its bounds. */
typedef union {
    float f;
    int32_t i;
} float_bits;
static int32_t order_key(float x)
{
    float_bits b;
    b.f = x;
    return b.i < 0 ? (int32_t)(0x80000000u - (uint32_t)b.i) : b.i;
}
static int lessf(float a, float b) { return order_key(a) < order_key(b); }
static float clampf(float x, float lo, float hi) { return lessf(x, lo) ? lo : (lessf(hi, x) ? hi : x); }
static float absf(float x)
{
    float_bits b;
    b.f = x;
    b.i &= 0x7fffffff;
    return b.f;
}

/* Single-precision sine and cosine with one shared range reduction (Cody-Waite, three parts of pi/4), by
   Cephes' minimax polynomials: within 1e-7 of the exact values (checked against libm's sin and cos over
   [-60, 60] rad), and cheaper than the soft-float sinf and cosf of libm. */
static void sin_cos(float x, float *s, float *c)
{
    float sign_s = 1.0f, sign_c = 1.0f, y, z, zz, ps, pc;
    int j, octant;
    if (lessf(x, 0.0f)) {
        x = -x;
        sign_s = -1.0f;
    }
    j = (int)(1.27323954473516f * x);
    y = (float)j;
    if (j & 1) {
        j += 1;
        y += 1.0f;
    }
    octant = j; /* y, as an integer */
    j &= 7;
    if (j > 3) {
        sign_s = -sign_s;
        sign_c = -sign_c;
        j -= 4;
    }
    if (j > 1) sign_c = -sign_c;
    /* below pi/4 (a heading error, mostly) there is nothing to reduce: x - 0 * C is x, so skipping is exact */
    z = octant == 0 ? x : ((x - y * 0.78515625f) - y * 2.4187564849853515625e-4f) - y * 3.77489497744594108e-8f;
    zz = z * z;
    ps = ((-1.9515295891e-4f * zz + 8.3321608736e-3f) * zz - 1.6666654611e-1f) * zz * z + z;
    pc = ((2.443315711809948e-5f * zz - 1.388731625493765e-3f) * zz + 4.166664568298827e-2f) * zz * zz
         - 0.5f * zz + 1.0f;
    if (j == 1 || j == 2) {
        *s = sign_s * pc;
        *c = sign_c * ps;
    } else {
        *s = sign_s * ps;
        *c = sign_c * pc;
    }
}

/* The arctangent by Cephes' minimax polynomial: within 1.4e-7 of atan over [-50, 50], and cheaper
   than atanf. */
static float arctan(float x)
{
    float sign = 1.0f, y = 0.0f, z;
    if (lessf(x, 0.0f)) {
        sign = -1.0f;
        x = -x;
    }
    if (lessf(2.414213562373095f, x)) {
        y = 1.5707963267948966f;
        x = -1.0f / x;
    } else if (lessf(0.4142135623730950f, x)) {
        y = 0.7853981633974483f;
        x = (x - 1.0f) / (x + 1.0f);
    }
    z = x * x;
    y += (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z - 3.33329491539e-1f)
         * z * x + x;
    return sign * y;
}

/* (21) / (27) in closed form (docs/paper.md), the denominator kept off E's singular set (Remark 4.2) */
static void smc_act(const float *obs, float *action)
{
    float xe = obs[0], ye = obs[1], te = obs[2], vr = obs[3], wr = obs[4];
    float s = lessf(vr, 0.0f) ? -1.0f : 1.0f;
    float sigma1 = SMC_C1 * te + s * arctan(ye);
    float sat1 = SMC_INV_DELTA1 > 0.0f ? clampf(sigma1 * SMC_INV_DELTA1, -1.0f, 1.0f)
                                       : (lessf(0.0f, sigma1) ? 1.0f : (lessf(sigma1, 0.0f) ? -1.0f : 0.0f));
    float sat2 = SMC_INV_DELTA2 > 0.0f ? clampf(xe * SMC_INV_DELTA2, -1.0f, 1.0f)
                                       : (lessf(0.0f, xe) ? 1.0f : (lessf(xe, 0.0f) ? -1.0f : 0.0f));
    float q = 1.0f + ye * ye;
    float den = SMC_C1 * q + s * xe;
    float w, v;
    if (lessf(den, SMC_MIN_DEN)) den = SMC_MIN_DEN;
    float sin_te, cos_te;
    sin_cos(te, &sin_te, &cos_te);
    w = (s * vr * sin_te + q * (SMC_C1 * wr + SMC_ETA1 * sat1)) / den;
    v = vr * cos_te + ye * w + SMC_ETA2 * sat2;
    action[0] = clampf(v * INV_MAX_V, -1.0f, 1.0f);
    action[1] = clampf(w * INV_MAX_W, -1.0f, 1.0f);
}

void wmr_policy_act(const float *obs, float *action) { smc_act(obs, action); }

/* the inverse of (8) with steering priority: the turn is kept whole, the speed gets the headroom left */
static void limit_setpoints(float v, float w, float *right, float *left)
{
    float half = clampf(w * (WHEEL_SEPARATION / (2.0f * WHEEL_RADIUS)), -SETPOINT_LIMIT, SETPOINT_LIMIT);
    float headroom = SETPOINT_LIMIT - absf(half);
    float mean = clampf(v * (1.0f / WHEEL_RADIUS), -headroom, headroom);
    *right = mean + half;
    *left = mean - half;
}

/* (29) on the speed error in rev/s, backward rectangles, anti-windup by clamping */
static float pi_step(float setpoint, float measured, float *integral)
{
    float error = (setpoint - measured) * INV_TWO_PI;
    float candidate = *integral + error * DT;
    float proportional = KP * error;
    float unclipped = proportional + KI * candidate;
    if (lessf(SUPPLY, absf(unclipped)) && lessf(0.0f, error * unclipped)) /* winding up: the integral holds */
        unclipped = proportional + KI * *integral;
    else
        *integral = candidate;
    return clampf(unclipped, -SUPPLY, SUPPLY);
}

void wmr_controller_reset(wmr_state *s)
{
    s->pi_integral[0] = s->pi_integral[1] = 0.0f;
    s->last_action[0] = s->last_action[1] = 0.0f;
    s->error_integral[0] = s->error_integral[1] = 0.0f;
    s->started = 0;
}

void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[5], const float wheel_speeds[2],
                         float voltages[2])
{
    float obs[WMR_OBS_DIM], action[2], right, left;
    float dx = ref[0] - pose[0], dy = ref[1] - pose[1];
    float c, sn;
    float te = ref[2] - pose[2] + PI_F; /* wrapped to [-pi, pi) below: floorf is far cheaper than fmodf */
    int i, k = 5;
    sin_cos(pose[2], &sn, &c);
    te -= TWO_PI_F * floorf(te * INV_TWO_PI);
    if (lessf(te, 0.0f)) te += TWO_PI_F;
    if (!lessf(te, TWO_PI_F)) te -= TWO_PI_F;
    obs[0] = clampf(c * dx + sn * dy, -POSITION_BOUND, POSITION_BOUND); /* (10) */
    obs[1] = clampf(-sn * dx + c * dy, -POSITION_BOUND, POSITION_BOUND);
    obs[2] = te - PI_F;
    obs[3] = ref[3];
    obs[4] = ref[4];
    if (TRACKS_ERROR_INTEGRAL && s->started) { /* only where the policy observes it: it costs 4 float operations */
        s->error_integral[0] = clampf(s->error_integral[0] + DT * obs[0], -INTEGRAL_LIMIT, INTEGRAL_LIMIT);
        s->error_integral[1] = clampf(s->error_integral[1] + DT * obs[1], -INTEGRAL_LIMIT, INTEGRAL_LIMIT);
    }
    for (i = 0; i < N_EXTRAS; ++i) {
        if (EXTRAS[i] == 0) {
            obs[k++] = clampf(wheel_speeds[0] * INV_MAX_WHEEL_SPEED, -WHEEL_SPEED_BOUND, WHEEL_SPEED_BOUND);
            obs[k++] = clampf(wheel_speeds[1] * INV_MAX_WHEEL_SPEED, -WHEEL_SPEED_BOUND, WHEEL_SPEED_BOUND);
        } else if (EXTRAS[i] == 1) {
            obs[k++] = s->last_action[0];
            obs[k++] = s->last_action[1];
        } else if (EXTRAS[i] == 2) {
            obs[k++] = s->error_integral[0];
            obs[k++] = s->error_integral[1];
        } else { /* fine_error: tanh(x_e / 5 mm), tanh(y_e / 5 mm) */
            obs[k++] = tanhf(obs[0] * INV_FINE_SCALE);
            obs[k++] = tanhf(obs[1] * INV_FINE_SCALE);
        }
    }
    wmr_policy_act(obs, action);
    s->last_action[0] = action[0];
    s->last_action[1] = action[1];
    s->started = 1;
    limit_setpoints(action[0] * MAX_V, action[1] * MAX_W, &right, &left);
    voltages[0] = pi_step(right, wheel_speeds[0], &s->pi_integral[0]);
    voltages[1] = pi_step(left, wheel_speeds[1], &s->pi_integral[1]);
}
