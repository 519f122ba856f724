"""A trained run's actor, with its observation normalisation and output squash, as ONNX (torch.onnx; check it with
onnxruntime, the ``export`` extra)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from wmr_gym.export.common import mlp_layers
from wmr_gym.rl.policies import SB3Policy


def export_onnx(policy: SB3Policy, path: Path) -> Path:
    """The run's actor with its observation normalisation (and the clip/tanh of its output) as ONNX."""
    import torch

    layers, activation, squash, output_clip = mlp_layers(policy)
    normalizer = policy.normalizer
    dim = layers[0][0].shape[1]
    mean = normalizer.obs_rms.mean if normalizer is not None else np.zeros(dim)
    inv_std = 1.0 / np.sqrt(normalizer.obs_rms.var + normalizer.epsilon) if normalizer is not None else np.ones(dim)
    clip_obs = float(normalizer.clip_obs) if normalizer is not None else 1e30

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
    with warnings.catch_warnings():  # the TorchScript exporter (exact for this MLP) warns that it is legacy
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(actor, (torch.zeros(1, dim),), str(path), input_names=["obs"], output_names=["action"],
                          dynamic_axes={"obs": {0: "batch"}, "action": {0: "batch"}}, dynamo=False)  # fmt: skip
    return path
