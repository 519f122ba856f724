"""What the float32 and the fixed-point C exports share: the header's API, the reset function, C literals, the
constants of the limiter and the PI loops (29), the laws' gains, and the actor's layers read off an SB3 policy."""

from __future__ import annotations

import numpy as np

from wmr_gym.controllers import FeedforwardController, KanayamaController, SlidingModeController
from wmr_gym.controllers.registry import REGISTRY, controller_names
from wmr_gym.envs.observation import POSITION_BOUND_LOST_DISTANCES, observation_feature
from wmr_gym.model.params import TWO_PI, RobotParams
from wmr_gym.rl.policies import ClassicalPolicy, SB3Policy

API_DECLARATIONS = """/* The policy: one observation in the env's layout (WMR_OBS_DIM floats) to the action in
   [-1, 1]^2. */
void wmr_policy_act(const float *obs, float *action);
/* One control period: pose estimate (x, y, theta), reference (x_r, y_r, theta_r, v_r, w_r; a policy that
   observes reference_ahead reads two more, v_r and w_r 0.2 s ahead: WMR_REF_DIM floats), measured wheel speeds
   (right, left; rad/s) to the motor voltages (right, left; V). */
void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[WMR_REF_DIM], const float wheel_speeds[2],
                         float voltages[2]);
void wmr_controller_reset(wmr_state *s);
"""  # the header's functions, the same for the float and the fixed-point export


def reference_dim(extras: tuple[str, ...] | list[str]) -> int:
    """WMR_REF_DIM, the floats of ``ref`` the firmware step reads: x_r, y_r, theta_r, v_r, w_r; then, for a policy
    that observes reference_preview, v_r and w_r 0.5 s and 1 s ahead (ref[5] to ref[8]); then, for one that observes
    reference_ahead, v_r and w_r 0.2 s ahead (always the last two)."""
    return 5 + sum(len(observation_feature(name).entries) for name in ("reference_preview", "reference_ahead")
                   if name in extras)


def reset_c(integral: str, zero: str) -> str:
    """wmr_controller_reset in C, for a wmr_state whose PI integrals are the field ``integral`` (zero: its 0)."""
    return f"""void wmr_controller_reset(wmr_state *s)
{{
    s->{integral}[0] = s->{integral}[1] = {zero};
    s->last_action[0] = s->last_action[1] = 0.0f;
    s->error_integral[0] = s->error_integral[1] = 0.0f;
    s->started = 0;
}}
"""


def float_literal(x: float) -> str:
    """A float32 C literal that round-trips the value's float32 rounding."""
    value = float(np.float32(x))
    if value == 0.0:
        return "0.0f"
    return f"{value:.9g}f" if ("e" in f"{value:.9g}" or "." in f"{value:.9g}") else f"{value:.9g}.0f"


def float_array(name: str, values: np.ndarray) -> str:
    flat = np.asarray(values, dtype=np.float32).ravel()
    body = ",\n    ".join(", ".join(float_literal(v) for v in flat[i : i + 6]) for i in range(0, len(flat), 6))
    return f"static const float {name}[{len(flat)}] = {{\n    {body}\n}};\n"


def command_and_pi_constants(p: RobotParams, lost_distance_m: float) -> dict[str, float]:
    """The constants of the observation's bound, the command limiter and the PI loops (29) that both the float and
    the fixed-point export define (by these names)."""
    return {
        "SETPOINT_LIMIT": p.wheel_setpoint_limit_rad_per_s, "MAX_V": p.max_linear_speed_m_per_s,
        "MAX_W": p.max_angular_speed_rad_per_s, "INV_MAX_V": 1.0 / p.max_linear_speed_m_per_s,
        "INV_MAX_W": 1.0 / p.max_angular_speed_rad_per_s, "KP": p.pi_kp_v_per_rev_s, "KI": p.pi_ki_v_per_rev,
        "SUPPLY": p.supply_voltage_v, "INV_TWO_PI": 1.0 / TWO_PI,
        "POSITION_BOUND": POSITION_BOUND_LOST_DISTANCES * lost_distance_m,
    }  # fmt: skip


def law_constants(controller: SlidingModeController | KanayamaController) -> dict[str, float]:
    """The gains the C of a law reads: the SMC's c1, eta1, eta2, 1/delta (0 for the sign function) and minimum
    denominator, or Kanayama's kx, ky, ktheta."""
    if isinstance(controller, SlidingModeController):
        return {"C1": controller.c1, "ETA1": controller.eta1, "ETA2": controller.eta2,
                "INV_DELTA1": 1.0 / controller.delta1 if controller.delta1 else 0.0,
                "INV_DELTA2": 1.0 / controller.delta2 if controller.delta2 else 0.0,
                "MIN_DEN": controller.min_denominator}  # fmt: skip
    return {"KX": controller.kx, "KY": controller.ky, "KTHETA": controller.ktheta}


# the laws the C export writes, each by the class whose gains its C reads: a registry entry's ``c_law`` must name
# one of them, and the controller it builds must be of that class (else its C would be another law's)
C_LAW_CLASSES: dict[str, type] = {
    "smc": SlidingModeController, "kanayama": KanayamaController, "feedforward": FeedforwardController,
}  # fmt: skip


def checked_c_law(name: str, controller: object) -> str:
    """The C law of the registry entry ``name`` built as ``controller``, or a one-line ValueError naming the entry
    where it has none, names a C law the export does not have, or is not of that law's class."""
    entry = REGISTRY.get(name)
    if entry is None or entry.c_law is None:
        exportable = [n for n in controller_names() if REGISTRY[n].c_law is not None]
        raise ValueError(f"cannot export the {name} controller: it brings no C (its registry entry's c_law is None); "
                         f"the C export has {exportable} and trained SB3 runs")  # fmt: skip
    law_class = C_LAW_CLASSES.get(entry.c_law)
    if law_class is None:
        raise ValueError(f"cannot export the {name} controller: its registry entry claims the C law {entry.c_law!r}, "
                         f"which the C export does not have (it has {list(C_LAW_CLASSES)})")  # fmt: skip
    if not isinstance(controller, law_class):
        raise ValueError(f"cannot export the {name} controller: its registry entry claims the C law {entry.c_law!r}, "
                         f"but it is a {type(controller).__name__}, not a {law_class.__name__}, so that C would not "
                         "be its law")  # fmt: skip
    return entry.c_law


def classical_kind(policy: ClassicalPolicy) -> str:
    """The C law of a classical policy ("smc" for "smc_tuned" too): its registry entry's ``c_law``, checked
    (``checked_c_law``); the feedforward alone is a residual's base only."""
    kind = checked_c_law(policy.name, policy.controller)
    if kind == "feedforward":
        exportable = [n for n in controller_names() if REGISTRY[n].c_law not in (None, "feedforward")]
        raise ValueError(f"cannot export the {policy.name} controller alone: its C is a residual's base; the C "
                         f"export has {exportable} and trained SB3 runs")  # fmt: skip
    return kind


def residual_base_law(policy: SB3Policy) -> str:
    """The C law that computes a residual run's base: its registry entry's ``c_law``, or a ValueError naming the
    bases the C export has."""
    base = policy.residual.controller if policy.residual else "smc"
    exported = [name for name in controller_names(residual_base=True) if REGISTRY[name].c_law is not None]
    if base not in exported:
        raise ValueError(f"cannot export {policy.name}: its residual's base is {base!r}; the C export has {exported}")
    return checked_c_law(base, getattr(policy, "base", None) or REGISTRY[base].build())


def mlp_layers(policy: SB3Policy) -> tuple[list[tuple[np.ndarray, np.ndarray]], str, str, float | None]:
    """The actor as [(W, b), ...] (W of shape (out, in)), its hidden activation, how its output is squashed, and
    the clip of the output before the squash (SAC with gSDE keeps its mean within +-clip_mean), or None."""
    import torch

    model = policy.model.policy
    if hasattr(model, "mlp_extractor"):  # PPO / A2C ActorCriticPolicy: action = clip(action_net(pi(obs)))
        modules = [*model.mlp_extractor.policy_net, model.action_net]
        squash = "clip"
    elif hasattr(model, "actor") and hasattr(model.actor, "latent_pi"):  # SAC: action = tanh(mu(latent_pi(obs)))
        mu = model.actor.mu  # with gSDE: Sequential(Linear, Hardtanh(-clip_mean, clip_mean))
        modules = [*model.actor.latent_pi, *(mu if isinstance(mu, torch.nn.Sequential) else [mu])]
        squash = "tanh"
    else:
        raise ValueError(f"cannot export a {type(model).__name__}: only SB3's PPO (ActorCriticPolicy) and SAC actors")
    layers, activations, output_clip = [], set(), None
    for k, module in enumerate(modules):
        if isinstance(module, torch.nn.Linear):
            weight, bias = module.weight.detach().cpu().numpy(), module.bias.detach().cpu().numpy()
            for name, values in (("weight", weight), ("bias", bias)):
                if not np.isfinite(values).all():
                    raise ValueError(f"cannot export {getattr(policy, 'name', 'the policy')}: layer {k}'s {name} "
                                     "holds non-finite values (NaN or inf)")  # fmt: skip
            layers.append((weight, bias))
        elif isinstance(module, (torch.nn.Tanh, torch.nn.ReLU)):
            activations.add(type(module).__name__)
        elif isinstance(module, torch.nn.Hardtanh) and k == len(modules) - 1 and module.min_val == -module.max_val:
            output_clip = float(module.max_val)
        else:
            raise ValueError(f"cannot export a layer of type {type(module).__name__}: Linear, Tanh and ReLU only "
                             "(and a symmetric Hardtanh on the output)")  # fmt: skip
    if len(activations) > 1:
        raise ValueError(f"cannot export mixed activations {sorted(activations)}")
    return layers, (activations.pop() if activations else "Tanh"), squash, output_clip


def normalizer_constants(policy: SB3Policy) -> tuple[np.ndarray, np.ndarray, float]:
    """(mean, 1 / std, clip) of the policy's observation normaliser, VecNormalize's float64 values (1 / std is
    1 / sqrt(var + epsilon)); without a normaliser, zeros, ones and 1e30 (no clip), one per network input."""
    normalizer = policy.normalizer
    if normalizer is None:
        dim = mlp_layers(policy)[0][0][0].shape[1]
        return np.zeros(dim), np.ones(dim), 1e30
    mean, inv_std = normalizer.obs_rms.mean, 1.0 / np.sqrt(normalizer.obs_rms.var + normalizer.epsilon)
    for name, values in (("mean", mean), ("1 / sqrt(var + epsilon)", inv_std), ("clip_obs", normalizer.clip_obs)):
        if not np.isfinite(values).all():
            raise ValueError(f"cannot export {getattr(policy, 'name', 'the policy')}: its normaliser's {name} holds "
                             "non-finite values (NaN or inf)")  # fmt: skip
    return mean, inv_std, float(normalizer.clip_obs)

