"""Export a controller of the comparison to self-contained C99 for a microcontroller, and a trained policy to ONNX.

    python -m wmr_gym.export smc --out build/smc                       # the paper's SMC
    python -m wmr_gym.export residual_ppo --out build/rppo --onnx              # an agent (seed 0), and ONNX
    python -m wmr_gym.export smc --fixed-point --out build/smc_q        # integer arithmetic (wmr_gym.export.c_fixed)
    python -m wmr_gym.export residual_ppo_tuned_frames --fixed-point --supervised --out build/safe  # supervised

Writes ``wmr_policy.h`` and ``wmr_policy.c`` into the folder: float32 arithmetic, no dynamic allocation, no library
beyond libm; they compile with ``-std=c99 -Wall -Werror``. Two entry points:

* ``void wmr_policy_act(const float *obs, float *action)``: the policy's map from one observation, in the env's
  layout (``WMR_OBS_DIM`` floats), to the action in [-1, 1]^2.
* ``void wmr_controller_step(wmr_state *s, const float pose[3], const float ref[WMR_REF_DIM],
  const float wheel_speeds[2], float voltages[2])``: one 10 ms control period on the robot, from the pose
  estimate (x, y, theta), the reference sample (x_r, y_r, theta_r, v_r, w_r; for an agent that observes
  ``reference_preview``, then v_r and w_r 0.5 s and 1 s ahead; for one that observes ``reference_ahead``, then v_r
  and w_r 0.2 s ahead, always the last two: ``WMR_REF_DIM`` floats) and the measured wheel speeds (right,
  left; rad/s) to the two motor voltages: the error transform (10), the observation (with the extra features the
  agent was trained with), the policy, the command limiter and the PI loops (29). Its state (PI integrals, last
  action, error integral) is the caller's ``wmr_state``; ``wmr_controller_reset(&s)`` starts an episode.

It covers the SMC (21)/(27) with its gains, the Kanayama law, the limiter, (10) and (29), and for a trained SB3 run
(PPO, or SAC) its MLP with the weights as const arrays, the VecNormalize statistics folded into the first layer's
input scaling, the residual composition with its base (the SMC with its gains, or the kinematic feedforward) in the
agent's travel and speed frames where it was trained in them, and the extra observation features. With ``--onnx`` the
run is also written as ``policy.onnx`` (the env's observation to the env's action: frames, normalisation, network,
residual composition) and ``network.onnx`` (the network alone, on the agent's view); see ``wmr_gym.export.onnx``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from wmr_gym.export.c_fixed import generate_fixed_c
from wmr_gym.export.c_float import generate_c
from wmr_gym.export.c_supervisor import supervise_c
from wmr_gym.export.onnx import export_onnx
from wmr_gym.model.checks import boolean
from wmr_gym.rl.policies import SB3Policy, load_policy
from wmr_gym.rl.supervisor import Supervised


def export(spec: str, out: Path, onnx: bool = False, fixed_point: bool = False, supervised: bool = False) -> list[Path]:
    """Write the C export of ``spec`` (anything load_policy takes) into ``out``; returns the files written.
    ``fixed_point``: the classical laws in integer arithmetic (wmr_gym.export.c_fixed), a trained run's network
    in int16/int32 (wmr_gym.export.quantize). ``supervised``: a trained run under the safety supervisor
    (``wmr_gym.rl.supervisor``: its default monitor, the tuned SMC as fallback), in the firmware step. Everything is
    generated before anything is written, so a refused export leaves no files."""
    if not str(out).strip():
        raise ValueError("--out must name a folder, got an empty path")
    if Path(out).exists() and not Path(out).is_dir():
        raise ValueError(f"--out must name a folder (new or existing), got the file {str(out)!r}")
    onnx, fixed_point, supervised = (boolean(name, value) for name, value in
                                     (("onnx", onnx), ("fixed_point", fixed_point), ("supervised", supervised)))
    policy = load_policy(spec)
    if onnx and not isinstance(policy, SB3Policy):
        raise ValueError(f"--onnx exports a trained run's network; {getattr(policy, 'name', spec)!r} has none")
    if supervised and not isinstance(policy, SB3Policy):
        raise ValueError(f"--supervised guards a trained run; {getattr(policy, 'name', spec)!r} is a classical law")
    if fixed_point and isinstance(policy, SB3Policy):  # the network in integers, the rest of the step in float32
        header, source = generate_c(policy, fixed_network=True)
    else:
        header, source = generate_fixed_c(policy) if fixed_point else generate_c(policy)
    if supervised:
        header, source = supervise_c(header, source, Supervised(policy))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "wmr_policy.h").write_text(header)
    (out / "wmr_policy.c").write_text(source)
    written = [out / "wmr_policy.h", out / "wmr_policy.c"]
    if onnx and isinstance(policy, SB3Policy):  # checked before anything was written
        written += export_onnx(policy, out / "policy.onnx")
    return written


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m wmr_gym.export", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("policy", help='"smc", "kanayama" or a run folder (anything load_policy takes)')
    parser.add_argument("--out", required=True, help="folder for wmr_policy.h and wmr_policy.c")
    parser.add_argument("--onnx", action="store_true", help="also write policy.onnx (a trained run only)")
    parser.add_argument("--fixed-point", action="store_true",
                        help="integer arithmetic instead of float32, for CPUs without an FPU: the SMC and Kanayama "
                             "whole, a trained run's network in int16 weights and int32 accumulators")
    parser.add_argument("--supervised", action="store_true",
                        help="a trained run under the safety supervisor (wmr_gym.rl.supervisor), the tuned SMC as "
                             "its fallback, in the firmware step")
    args = parser.parse_args(argv)
    try:
        written = export(args.policy, args.out, args.onnx, args.fixed_point, args.supervised)
    except ValueError as exc:  # a user error: one line, exit status 2
        parser.error(str(exc))
    except OSError as exc:  # a folder that cannot be made or written
        parser.error(f"--out {args.out!r}: {exc.strerror or exc}")
    for path in written:
        print(f"wrote {path}")
