# agents/configs/distill_mpc_kanayama.yml with half the training episodes on random constant circles over the whole
# feasible (v, w) range, slightly past the smooth references' edges (reference "random_mixed": half "random", half
# "random_circle", |v_r| 0.08 to 0.36 m/s, |w_r| to 1.8 rad/s where the wheels allow it): steady tracking, which
# the smooth random references visit only in passing, gets labels of its own. Everything else is that config's:
# The MPC distilled onto the tuned Kanayama law (agents/distill.py; wmr_gym.rl.distill): agents/configs/distill_mpc.yml
# with the residual's base the tuned Kanayama law instead of the kinematic feedforward. The student's output is the
# law's command plus a learned correction, with full authority (scale 1), in the travel and speed frames: where the
# MPC and the law agree (near the reference, at steady state) the target is close to zero, so that the network's
# regression error no longer sets the last millimetres, and the law's feedback holds the robot where the network
# leaves an offset. The same 64-64 tanh actor and PPO entries (for agents/train.py --init-from).
WMRTrackRandom-v0: &wmrtrack
  n_envs: 128
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 5e-5
  target_kl: 0.01
  clip_range: 0.1
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: kanayama_tuned
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']
    reference: random_mixed

WMRTrack-v0: *wmrtrack
