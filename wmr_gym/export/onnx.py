"""A trained run as ONNX (torch.onnx; check it with onnxruntime, the ``export`` extra), in two graphs:

* ``policy.onnx``: the env's observation ``obs`` (batch, WMR_OBS_DIM) to the env's action ``action`` (batch, 2), as
  ``policy.predict`` gives it: the agent's travel and speed frames, the observation normalisation, the network and
  its output squash, the action back in the env's frame and, for a residual agent, the composition with its base law
  (the SMC or Kanayama's law with its gains, or the kinematic feedforward, at the nominal robot's command limits)
  and its fade;
* ``network.onnx``: the network alone, from the observation as the agent sees it (in its frames) to its own
  action (before the residual composition): what a user who composes it by hand needs.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from wmr_gym.controllers import FeedforwardController, KanayamaController, SlidingModeController
from wmr_gym.envs.observation import (
    SPEED_FRAME_FLOOR_M_PER_S,
    SPEED_FRAME_NOMINAL_M_PER_S,
    speed_frame_power,
    travel_frame_entry,
)
from wmr_gym.export.common import mlp_layers, normalizer_constants
from wmr_gym.rl.policies import SB3Policy


def export_onnx(policy: SB3Policy, path: Path) -> list[Path]:
    """``path`` (policy.onnx: the env's observation to the env's action) and network.onnx beside it (the agent's
    view to the network's action); returns both."""
    import torch

    layers, activation, squash, output_clip = mlp_layers(policy)
    mean, inv_std, clip_obs = normalizer_constants(policy)
    dim = layers[0][0].shape[1]

    class Actor(torch.nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.register_buffer("mean", torch.tensor(mean, dtype=torch.float32))
            self.register_buffer("inv_std", torch.tensor(inv_std, dtype=torch.float32))
            self.linears = torch.nn.ModuleList()
            for w, b in layers:
                linear = torch.nn.Linear(w.shape[1], w.shape[0])
                linear.weight.data, linear.bias.data = torch.tensor(w), torch.tensor(b)
                self.linears.append(linear)
            self.act = torch.nn.Tanh() if activation == "Tanh" else torch.nn.ReLU()

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            x = torch.clamp((obs - self.mean) * self.inv_std, -clip_obs, clip_obs)  # type: ignore[operator]  # registered buffers are tensors
            for k, linear in enumerate(self.linears):
                x = linear(x)
                if k < len(self.linears) - 1:
                    x = self.act(x)
            if squash == "clip":
                return torch.clamp(x, -1.0, 1.0)
            return torch.tanh(x if output_clip is None else torch.clamp(x, -output_clip, output_clip))

    actor = Actor().eval()
    path = Path(path)
    network_path = path.with_name("network.onnx")
    whole = env_policy_module(actor, policy).eval()
    for module, target in ((whole, path), (actor, network_path)):
        with warnings.catch_warnings():  # the TorchScript exporter (exact for these graphs) warns that it is legacy
            warnings.simplefilter("ignore", DeprecationWarning)
            torch.onnx.export(module, (torch.zeros(1, dim),), str(target), input_names=["obs"],
                              output_names=["action"], dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}},
                              dynamo=False)  # fmt: skip
    return [path, network_path]


def env_policy_module(actor: Any, policy: SB3Policy) -> Any:
    """The torch module of policy.onnx: ``wmr_gym.rl.policies.SB3Policy.predict`` in float32 tensors."""
    import torch

    features = policy.observation_features
    travel, speed = policy._frames
    residual = policy.residual
    base: Any = policy.base  # bound to the nominal limits (with_limits) when loaded
    index = {name: k for k, name in enumerate(features)}
    source = [index[travel_frame_entry(name)[0]] for name in features]
    sign = [travel_frame_entry(name)[1] for name in features]
    power = [float(speed_frame_power(name)) for name in features]
    inverse = (1.0 / base.max_linear_speed_m_per_s, 1.0 / base.max_angular_speed_rad_per_s) if base else (1.0, 1.0)
    scale = np.asarray(residual.scale if residual else (1.0, 1.0), dtype=np.float32)
    # constants of the traced graph
    source_index = torch.tensor(source, dtype=torch.long)
    signs, powers = torch.tensor(sign, dtype=torch.float32), torch.tensor(power, dtype=torch.float32)
    scales, inv_limits = torch.tensor(scale, dtype=torch.float32), torch.tensor(inverse, dtype=torch.float32)
    fade_m, fade_start = (residual.fade_m, residual.fade_start_m) if residual else (None, 0.0)
    # where the base law reads v_r and w_r: the current ones, or those 0.2 s ahead (base_ahead)
    ahead = (3, 4) if policy.base_ahead is None else (policy.base_ahead, policy.base_ahead + 1)

    class EnvPolicy(torch.nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.actor = actor

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            backwards = obs[:, 3:4] < 0.0
            seen = torch.where(backwards, obs[:, source_index] * signs, obs) if travel else obs
            k = torch.clamp(obs[:, 3:4].abs(), min=SPEED_FRAME_FLOOR_M_PER_S) / SPEED_FRAME_NOMINAL_M_PER_S
            if speed:
                seen = seen * k**powers
            action = self.actor(seen)
            if base is None:
                return action
            if speed:
                action = action * k
            if travel:
                action = torch.cat([torch.where(backwards, -action[:, :1], action[:, :1]), action[:, 1:]], dim=1)
            residual_action = action * scales
            if fade_m is not None:
                distance = torch.sqrt(obs[:, 0:1] ** 2 + obs[:, 1:2] ** 2)
                gain = torch.clamp((distance - fade_start) / (fade_m - fade_start), 0.0, 1.0)
                residual_action = residual_action * gain
            return torch.clamp(self._base(obs) + residual_action, -1.0, 1.0)

        def _base(self, obs: torch.Tensor) -> torch.Tensor:
            xe, ye, te, vr, wr = (obs[:, i : i + 1] for i in (0, 1, 2, *ahead))
            if isinstance(base, FeedforwardController):
                v, w = vr * torch.cos(te), wr
            elif isinstance(base, KanayamaController):
                v = vr * torch.cos(te) + base.kx * xe
                w = wr + vr * base.ky * ye + torch.abs(vr) * base.ktheta * torch.sin(te)
            else:
                assert isinstance(base, SlidingModeController)
                s = torch.where(vr >= 0.0, torch.ones_like(vr), -torch.ones_like(vr))
                sigma1 = base.c1 * te + s * torch.atan(ye)  # (16) / (27)
                sat1 = torch.clamp(sigma1 / base.delta1, -1.0, 1.0) if base.delta1 else torch.sign(sigma1)
                sat2 = torch.clamp(xe / base.delta2, -1.0, 1.0) if base.delta2 else torch.sign(xe)
                q = 1.0 + ye * ye
                denominator = torch.clamp(base.c1 * q + s * xe, min=base.min_denominator)  # Remark 4.2
                w = (s * vr * torch.sin(te) + q * (base.c1 * wr + base.eta1 * sat1)) / denominator  # (21)
                v = vr * torch.cos(te) + ye * w + base.eta2 * sat2  # (21)
            return torch.clamp(torch.cat([v, w], dim=1) * inv_limits, -1.0, 1.0)

    return EnvPolicy()
