"""The float32 C export of a policy (``generate_c``): the classical laws, and a trained run's MLP with its
normalisation, residual base, frames and extra features; see ``wmr_gym.export`` for the interface."""

from __future__ import annotations

from typing import Any

import numpy as np

from wmr_gym.controllers import KanayamaController, SlidingModeController
from wmr_gym.envs.observation import (
    SPEED_FRAME_FLOOR_M_PER_S,
    SPEED_FRAME_NOMINAL_M_PER_S,
    feature_names,
    feature_registry,
    speed_frame_power,
    travel_frame_entry,
)
from wmr_gym.export.common import (
    API_DECLARATIONS,
    classical_kind,
    command_and_pi_constants,
    float_array,
    float_literal,
    law_constants,
    mlp_layers,
    normalizer_constants,
    reference_dim,
    reset_c,
    residual_base_law,
)
from wmr_gym.model.params import TWO_PI, RobotParams
from wmr_gym.rl.policies import ClassicalPolicy, SB3Policy

MEAN_SPLIT_THRESHOLD = 1e-6  # normalised input units: see generate_c

SIN_COS_C = """/* Single-precision sine and cosine with one shared range reduction (Cody-Waite, three parts of pi/4), by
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

"""

ARCTAN_C = """/* The arctangent by Cephes' minimax polynomial: within 1.4e-7 of atan over [-50, 50], and cheaper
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

"""

SMC_C = """/* (21) / (27) in closed form (docs/paper.md), the denominator kept off E's singular set (Remark 4.2) */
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

"""

KANAYAMA_C = """/* Kanayama et al. (1990), with |v_r| in the heading term */
static void kanayama_act(const float *obs, float *action)
{
    float xe = obs[0], ye = obs[1], te = obs[2], vr = obs[3], wr = obs[4];
    float sin_te, cos_te, v, w;
    sin_cos(te, &sin_te, &cos_te);
    v = vr * cos_te + KAN_KX * xe;
    w = wr + vr * KAN_KY * ye + absf(vr) * KAN_KTHETA * sin_te;
    action[0] = clampf(v * INV_MAX_V, -1.0f, 1.0f);
    action[1] = clampf(w * INV_MAX_W, -1.0f, 1.0f);
}

"""


FEEDFORWARD_C = """/* the kinematic feedforward (wmr_gym.controllers.FeedforwardController): v_r cos(theta_e), w_r */
static void feedforward_act(const float *obs, float *action)
{
    float sin_te, cos_te;
    sin_cos(obs[2], &sin_te, &cos_te);
    action[0] = clampf(obs[3] * cos_te * INV_MAX_V, -1.0f, 1.0f);
    action[1] = clampf(obs[4] * INV_MAX_W, -1.0f, 1.0f);
}

"""


def ahead_copy_c(index: int, indent: str) -> str:
    """C lines that copy the observation's error state into ``ahead[5]`` with v_r and w_r taken from
    ``obs[index]`` and ``obs[index + 1]`` (the reference_ahead entries), for a law that reads them."""
    return (f"{indent}float ahead[5];\n{indent}ahead[0] = obs[0]; ahead[1] = obs[1]; ahead[2] = obs[2]; "
            f"ahead[3] = obs[{index}]; ahead[4] = obs[{index + 1}];\n")


def extra_branches(features: list) -> str:
    """The firmware step's if-chain over ``EXTRAS[i]`` that appends each feature's entries to ``obs``: one branch
    per feature of the C export, in registry order (its code is its position), the last one the else."""
    lines = []
    for code, feature in enumerate(features):
        comment = f" /* {feature.name}: {feature.c_comment} */" if feature.c_comment else ""
        if code == 0:
            lines.append(f"        if (EXTRAS[i] == {code}) {{{comment}")
        elif code == len(features) - 1:
            lines.append(f"        }} else {{{comment}")
        else:
            lines.append(f"        }} else if (EXTRAS[i] == {code}) {{{comment}")
        lines += [f"            {statement}" for statement in feature.c_values]
    lines.append("        }")
    return "\n".join(lines)


def frames_c(features: tuple[str, ...], travel_frame: bool, speed_frame: bool) -> str:
    """C of ``agent_view`` (the observation as the agent sees it, ``wmr_gym.rl.residual.agent_observation``) and
    ``env_action`` (its action in the env's frame, ``wmr_gym.rl.residual.env_action``) for the given frames."""
    index = {name: k for k, name in enumerate(features)}
    view = ["    int i;", "    for (i = 0; i < WMR_OBS_DIM; ++i) view[i] = obs[i];"]
    action = []
    if travel_frame:  # (TRAVEL_FRAME) the front and back exchanged where v_r < 0
        moves = []
        for k, name in enumerate(features):
            source, sign = travel_frame_entry(name)
            moves.append(f"view[{k}] = {'-' if sign < 0 else ''}obs[{index[source]}];")
        view.append("    if (lessf(obs[3], 0.0f)) {")
        view += [f"        {move}" for move in moves]
        view.append("    }")
        action.append("    if (lessf(obs[3], 0.0f)) action[0] = -action[0];")
    if speed_frame:  # (SPEED_FRAME) speeds over k, time integrals times k, the action times k
        # 1 / k, where the wrapper's k ** -1 (libm's powf) is 1 ULP off it for 0.05 % of k: v_r / k, nearly
        # constant, enters the network times 1 / its std (about 1e4), so there the action moves by about 1e-5
        view.insert(0, "    float k = speed_factor(obs), inv_k = 1.0f / k;")
        for k, name in enumerate(features):
            if speed_frame_power(name):
                view.append(f"    view[{k}] *= {'k' if speed_frame_power(name) > 0 else 'inv_k'};")
        action.insert(0, "    float k = speed_factor(obs);\n    action[0] *= k;\n    action[1] *= k;")
    floor, nominal = float_literal(SPEED_FRAME_FLOOR_M_PER_S), float_literal(SPEED_FRAME_NOMINAL_M_PER_S)
    speed_factor = f"""/* the speed frame's k = max(|v_r|, floor) / nominal speed (m/s) */
static float speed_factor(const float *obs)
{{
    float v = absf(obs[3]);
    return (lessf(v, {floor}) ? {floor} : v) / {nominal};
}}

"""
    newline = "\n"
    named = " and ".join(name for name, on in (("travel", travel_frame), ("speed", speed_frame)) if on)
    named += " frames" if travel_frame and speed_frame else " frame"
    return f"""{speed_factor if speed_frame else ""}/* the observation as the agent sees it, in its {named} */
static void agent_view(const float *obs, float *view)
{{
{newline.join(view)}
}}

/* the agent's action, chosen in its frames, in the env's: obs is the env's own observation */
static void env_action(const float *obs, float *action)
{{
{newline.join(action)}
}}

"""


def _export_kind(policy: Any) -> tuple[str, str | None, tuple[str, ...]]:
    """(what the C computes: "smc", "kanayama" or "mlp"; a residual run's base as its C law, or None; the extra
    observation features), or a ValueError naming what the export has."""
    if isinstance(policy, ClassicalPolicy):
        return classical_kind(policy), None, tuple(policy.env_kwargs.get("extra_observations", ()))
    if isinstance(policy, SB3Policy):
        base_law = residual_base_law(policy) if policy.residual else None
        return "mlp", base_law, tuple(policy.env_kwargs.get("extra_observations", ()))
    raise ValueError(f"cannot export {getattr(policy, 'name', policy)!r}: the C export has the SMC, Kanayama "
                     "(paper or tuned gains) and trained SB3 runs; the MPC's real-time iteration alone is "
                     "generated by wmr_gym.export.c_mpc.generate_mpc_c")  # fmt: skip


def _law_gains(policy: Any, kind: str) -> tuple[SlidingModeController, KanayamaController]:
    """The laws' gains the C reads: the exported controller's own, or (for a residual run) its base's; the other
    law's defaults (unused)."""
    smc = policy.controller if kind == "smc" else getattr(policy, "base", None)
    kanayama = policy.controller if kind == "kanayama" else getattr(policy, "base", None)
    return (smc if isinstance(smc, SlidingModeController) else SlidingModeController(),
            kanayama if isinstance(kanayama, KanayamaController) else KanayamaController())  # fmt: skip


def _exported_features(policy: Any, extras: tuple[str, ...]) -> dict[str, Any]:
    """The features the C export has code for (in registry order); a ValueError if ``extras`` needs another."""
    exported = {name: f for name, f in feature_registry().items() if f.c_values is not None}
    missing = [name for name in extras if name not in exported]
    if missing:
        raise ValueError(f"cannot export {policy.name}: the C export has no code for the features {missing} "
                         f"(it has {list(exported)})")  # fmt: skip
    return exported


def _defines(kind: str, extras: tuple[str, ...], obs_dim: int) -> list[str]:
    return [
        f"#define WMR_OBS_DIM {obs_dim}",
        f"#define WMR_REF_DIM {reference_dim(extras)}" + (
            " /* ref[5] to ref[8]: v_r and w_r 0.5 s and 1 s ahead (reference_preview) */"
            if "reference_preview" in extras else ""),
        f"#define WMR_AHEAD_DIM {2 if 'reference_ahead' in extras else 0} /* the last of ref: reference_ahead */",
        f"#define WMR_POLICY_{kind.upper()} 1",
    ]  # fmt: skip


def _constants_c(p: RobotParams, lost_distance_m: float, exported: dict[str, Any], smc: SlidingModeController,
                 kanayama: KanayamaController) -> str:  # fmt: skip
    feature_constants = {k: v for f in exported.values() for k, v in f.c_constants(p.max_wheel_speed_rad_per_s).items()}
    constants = {
        "WHEEL_RADIUS": p.wheel_radius_m, "WHEEL_SEPARATION": p.wheel_separation_m,
        **command_and_pi_constants(p, lost_distance_m), "DT": p.control_dt_s, "PI_F": np.pi, "TWO_PI_F": TWO_PI,
        **feature_constants,
        **{f"SMC_{name}": value for name, value in law_constants(smc).items()},
        **{f"KAN_{name}": value for name, value in law_constants(kanayama).items()},
    }  # fmt: skip
    return "\n".join(f"#define {name} {float_literal(value)}" for name, value in constants.items())


def _network_arrays(layers: list, activation: str, mean: Any, inv_std: Any, clip_obs: float,
                    fixed_network: bool) -> tuple[str, bool]:  # fmt: skip
    """The network's constants (or, with ``fixed_network``, its integer C) and whether the mean is split in two."""
    if fixed_network:  # the network normalises its input itself, in integers (wmr_gym.export.quantize)
        from wmr_gym.export.quantize import FixedPointNetwork

        return "\n" + FixedPointNetwork(layers, activation, clip_obs, mean=mean, inv_std=inv_std).c_source(), False
    arrays = float_array("OBS_MEAN", mean) + float_array("OBS_INV_STD", inv_std)
    # An input of (nearly) constant value (v_r / k in the speed frame) has a tiny variance, and the float32 rounding
    # of its mean, times its 1/std, would move the network's input (VecNormalize computes it in float64): where
    # that exceeds 1e-6, the mean's rounding error is kept as a second float and subtracted after it (the first
    # difference is then exact: Sterbenz).
    mean_low = (np.asarray(mean, np.float64) - np.asarray(mean, np.float32).astype(np.float64)).astype(np.float32)
    split_mean = bool(np.max(np.abs(mean_low * inv_std)) > MEAN_SPLIT_THRESHOLD)
    if split_mean:
        arrays += float_array("OBS_MEAN_LOW", mean_low)
    arrays += f"#define OBS_CLIP {float_literal(clip_obs)}\n"
    for k, (w, b) in enumerate(layers):
        arrays += float_array(f"W{k}", w) + float_array(f"B{k}", b)
    return arrays, split_mean


def _squash_c(out: str, squash: str, output_clip: float | None) -> str:
    """The network's output to the action in [-1, 1]: SB3's clip, or tanh of the (clipped) mean."""
    if squash == "clip":
        return f"    action[0] = clampf({out}[0], -1.0f, 1.0f);\n    action[1] = clampf({out}[1], -1.0f, 1.0f);"
    bound = None if output_clip is None else (float_literal(-output_clip), float_literal(output_clip))
    clipped = [f"{out}[{i}]" if bound is None else f"clampf({out}[{i}], {bound[0]}, {bound[1]})" for i in (0, 1)]
    return f"    action[0] = tanhf({clipped[0]});\n    action[1] = tanhf({clipped[1]});"


def _compose_c(policy: Any, base_law: str | None) -> str:
    """A residual run's composition with its base law (``wmr_gym.rl.residual.compose``), or ""."""
    residual = policy.residual
    if not residual:
        return ""
    base = {"feedforward": "feedforward_act", "kanayama": "kanayama_act"}.get(str(base_law), "smc_act")
    sv, sw = residual.scale
    fade_m, fade_start = residual.fade_m, residual.fade_start_m
    gain = "1.0f"
    if fade_m is not None:
        gain = (f"clampf((sqrtf(obs[0] * obs[0] + obs[1] * obs[1]) - {float_literal(fade_start)}) * "
                f"{float_literal(1.0 / (fade_m - fade_start))}, 0.0f, 1.0f)")  # fmt: skip
    in_env_frame = "        env_action(obs, action);\n" if any(residual.frames) else ""
    base_input, ahead = "obs", ""
    if policy.base_ahead is not None:  # the law reads v_r and w_r 0.2 s ahead (the reference_ahead entries)
        base_input, ahead = "ahead", ahead_copy_c(policy.base_ahead, "        ")
    return f"""    {{ /* residual: clip(base(obs) + scale * a * fade, -1, 1), a in the env's frame */
        float base[2];
        float gain = {gain};
{ahead}{in_env_frame}        {base}({base_input}, base);
        action[0] = clampf(base[0] + action[0] * {float_literal(sv)} * gain, -1.0f, 1.0f);
        action[1] = clampf(base[1] + action[1] * {float_literal(sw)} * gain, -1.0f, 1.0f);
    }}
"""


def _dense_c(activation: str) -> str:
    act = "tanhf(x)" if activation == "Tanh" else "(lessf(0.0f, x) ? x : 0.0f)"
    return f"""
static void dense(const float *w, const float *bias, const float *in, float *out, int n_in, int n_out, int hidden)
{{
    int i, j;
    for (i = 0; i < n_out; ++i) {{
        float x = bias[i];
        for (j = 0; j < n_in; ++j) x += w[i * n_in + j] * in[j];
        out[i] = hidden ? {act} : x;
    }}
}}
"""


def _normalise_c(view_input: str, split_mean: bool) -> str:
    """The float network's input: VecNormalize's (view - mean) / std, clipped (the mean in two floats if split)."""
    difference = f"({view_input}[i] - OBS_MEAN[i])"
    difference = f"({difference} - OBS_MEAN_LOW[i])" if split_mean else difference
    return f"""    for (i = 0; i < WMR_OBS_DIM; ++i)
        a[i] = clampf({difference} * OBS_INV_STD[i], -OBS_CLIP, OBS_CLIP);
"""


def _network_c(policy: Any, obs_dim: int, base_law: str | None, fixed_network: bool) -> str:
    """``wmr_policy_act`` of a trained run: its view of the observation, the normalisation, the network, the squash
    and (a residual run) the composition with its base law."""
    layers, activation, squash, output_clip = mlp_layers(policy)
    mean, inv_std, clip_obs = normalizer_constants(policy)
    sizes = [layers[0][0].shape[1]] + [w.shape[0] for w, _ in layers]
    if sizes[0] != obs_dim:
        raise ValueError(f"the network takes {sizes[0]} inputs, the observation has {obs_dim}")
    mlp, split_mean = _network_arrays(layers, activation, mean, inv_std, clip_obs, fixed_network)
    view_input = "obs"
    if policy.residual and any(policy.residual.frames):
        mlp += frames_c(policy.observation_features, *policy.residual.frames)
        view_input = "view"
    calls = []
    for k in range(len(layers)):
        src, dst = ("a", "b") if k % 2 == 0 else ("b", "a")
        calls.append(f"    dense(W{k}, B{k}, {src}, {dst}, {sizes[k]}, {sizes[k + 1]}, {int(k != len(layers) - 1)});")
    out = "net" if fixed_network else ("b" if len(layers) % 2 == 1 else "a")
    view_declaration = ", view[WMR_OBS_DIM]" if view_input == "view" else ""
    view_call = "    agent_view(obs, view);\n" if view_input == "view" else ""
    if fixed_network:  # the network normalises the agent's view itself
        dense, arrays, counter, normalise = "", "net[2]", "", ""
        calls = [f"    fixed_network({view_input}, net);"]
    else:
        dense, arrays, counter = _dense_c(activation), f"a[{max(sizes)}], b[{max(sizes)}]", "    int i;\n"
        normalise = _normalise_c(view_input, split_mean)
    return f"""{mlp}{dense}
void wmr_policy_act(const float *obs, float *action)
{{
    float {arrays}{view_declaration};
{counter}{view_call}{normalise}{chr(10).join(calls)}
{_squash_c(out, squash, output_clip)}
{_compose_c(policy, base_law)}}}
"""


def _classical_c(policy: Any, kind: str) -> str:
    """``wmr_policy_act`` of a classical law, fed v_r and w_r 0.2 s ahead where it reads them so."""
    act = "smc_act" if kind == "smc" else "kanayama_act"
    if getattr(policy, "ahead", None) is None:
        return f"void wmr_policy_act(const float *obs, float *action) {{ {act}(obs, action); }}\n"
    return (f"void wmr_policy_act(const float *obs, float *action)\n{{\n"
            f"{ahead_copy_c(policy.ahead, '    ')}    {act}(ahead, action);\n}}\n")  # fmt: skip


def _laws_c(kind: str, base_law: str | None) -> str:
    """The C of the laws the step calls: the exported one, or a residual run's base."""
    uses_smc = kind == "smc" or base_law == "smc"
    uses_kanayama = kind == "kanayama" or base_law == "kanayama"
    laws = SIN_COS_C + (ARCTAN_C + SMC_C if uses_smc else "") + (KANAYAMA_C if uses_kanayama else "")
    return laws + (FEEDFORWARD_C if base_law == "feedforward" else "")


def generate_c(policy: Any, params: RobotParams | None = None, lost_distance_m: float = 1.0,
               fixed_network: bool = False) -> tuple[str, str]:  # fmt: skip
    """(header, source) of the C export of ``policy`` (a ClassicalPolicy for "smc"/"kanayama", or an SB3Policy),
    assembled from its parts: the policy's kind and base law, the features it observes, the laws' gains, the
    network (or the classical law's call), the laws' C and the firmware step around them. ``fixed_network``: a
    trained run's network in integer arithmetic (``wmr_gym.export.quantize``; the rest of the step, the
    normalisation, frames, base law and PI loops, stays float32)."""
    p = params or RobotParams()
    kind, base_law, extras = _export_kind(policy)
    smc, kanayama = _law_gains(policy, kind)
    obs_dim = len(feature_names(extras))
    exported = _exported_features(policy, extras)
    defines = _defines(kind, extras, obs_dim)
    consts = _constants_c(p, lost_distance_m, exported, smc, kanayama)
    codes = {name: k for k, name in enumerate(exported)}
    extra_list = ", ".join(str(codes[name]) for name in extras) or "-1"
    network = kind == "mlp"
    body_policy = _network_c(policy, obs_dim, base_law, fixed_network) if network else _classical_c(policy, kind)
    laws = _laws_c(kind, base_law)
    arithmetic = "float32, the network in integers (--fixed-point)" if fixed_network and network else "float32"
    if fixed_network and network:
        defines.append("#define WMR_FIXED_POINT_NETWORK 1")
    header = f"""/* wmr_policy.h: the {kind} controller of wmr-gym (python -m wmr_gym.export). C99, {arithmetic}. */
#ifndef WMR_POLICY_H
#define WMR_POLICY_H

{chr(10).join(defines)}

/* What the firmware keeps between control periods (zero it with wmr_controller_reset). */
typedef struct {{
    float pi_integral[2];   /* (right, left), rev: the PI loops (29) */
    float last_action[2];   /* the previous action in [-1, 1] */
    float error_integral[2];/* integrals of x_e and y_e, m s */
    int started;            /* 0 until the first step of an episode */
}} wmr_state;

{API_DECLARATIONS}
#endif
"""
    source = f"""/* wmr_policy.c: exported by python -m wmr_gym.export. No dynamic allocation; libm only. */
#include <math.h>
#include <stdint.h>
#include "wmr_policy.h"

{consts}

static const int EXTRAS[] = {{{extra_list}}};
#define N_EXTRAS {len(extras)}
#define TRACKS_ERROR_INTEGRAL {int("error_integral" in extras)}

/* Comparisons without soft-float library calls (the Cortex-M3 has no FPU; each float compare would be one): for
   floats that are not NaN, the sign-magnitude bit patterns mapped to two's complement order like the values (-0
   and +0 equal). A NaN orders beyond every number, so a clamp maps it to one of its bounds. */
typedef union {{
    float f;
    int32_t i;
}} float_bits;
static int32_t order_key(float x)
{{
    float_bits b;
    b.f = x;
    return b.i < 0 ? (int32_t)(0x80000000u - (uint32_t)b.i) : b.i;
}}
static int lessf(float a, float b) {{ return order_key(a) < order_key(b); }}
static float clampf(float x, float lo, float hi) {{ return lessf(x, lo) ? lo : (lessf(hi, x) ? hi : x); }}
static float absf(float x)
{{
    float_bits b;
    b.f = x;
    b.i &= 0x7fffffff;
    return b.f;
}}

{laws}{body_policy}
/* the inverse of (8) with steering priority: the turn is kept whole, the speed gets the headroom left */
static void limit_setpoints(float v, float w, float *right, float *left)
{{
    float half = clampf(w * (WHEEL_SEPARATION / (2.0f * WHEEL_RADIUS)), -SETPOINT_LIMIT, SETPOINT_LIMIT);
    float headroom = SETPOINT_LIMIT - absf(half);
    float mean = clampf(v * (1.0f / WHEEL_RADIUS), -headroom, headroom);
    *right = mean + half;
    *left = mean - half;
}}

/* (29) on the speed error in rev/s, backward rectangles, anti-windup by clamping */
static float pi_step(float setpoint, float measured, float *integral)
{{
    float error = (setpoint - measured) * INV_TWO_PI;
    float candidate = *integral + error * DT;
    float proportional = KP * error;
    float unclipped = proportional + KI * candidate;
    if (lessf(SUPPLY, absf(unclipped)) && lessf(0.0f, error * unclipped)) /* winding up: the integral holds */
        unclipped = proportional + KI * *integral;
    else
        *integral = candidate;
    return clampf(unclipped, -SUPPLY, SUPPLY);
}}

{reset_c("pi_integral", "0.0f")}
void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[WMR_REF_DIM], const float wheel_speeds[2],
                         float voltages[2])
{{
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
    if (TRACKS_ERROR_INTEGRAL && s->started) {{ /* only where the policy observes it: it costs 4 float operations */
        s->error_integral[0] = clampf(s->error_integral[0] + DT * obs[0], -INTEGRAL_LIMIT, INTEGRAL_LIMIT);
        s->error_integral[1] = clampf(s->error_integral[1] + DT * obs[1], -INTEGRAL_LIMIT, INTEGRAL_LIMIT);
    }}
    for (i = 0; i < N_EXTRAS; ++i) {{
{extra_branches(list(exported.values()))}
    }}
    wmr_policy_act(obs, action);
    s->last_action[0] = action[0];
    s->last_action[1] = action[1];
    s->started = 1;
    limit_setpoints(action[0] * MAX_V, action[1] * MAX_W, &right, &left);
    voltages[0] = pi_step(right, wheel_speeds[0], &s->pi_integral[0]);
    voltages[1] = pi_step(left, wheel_speeds[1], &s->pi_integral[1]);
}}
"""
    return header, source


