# agents/configs/distill_mpc_kanayama_ahead_envelope_top.yml fitted through a fade (docs/deployment.md, "Fitted
# through its fade"): the residual carries a 0.3 m fade, and the distillation fits the applied action, not the
# network's raw output. Each label is the MPC's correction divided by the fade's factor d / 0.3 m (d the position
# error), and each state weighs the factor squared (wmr_gym.rl.distill.target_weights), so that base + fade *
# correction imitates the MPC wherever the fade lets the network act, and the tuned Kanayama law alone holds the
# reference. A fade added after the fit instead cuts a correction fitted at full strength (the deployment answer's
# 0.7 m fade: to a third at 0.25 m from the reference). Run with --n-envs 64 (6.25 s of each robot a round, four
# times the transients of 16 robots' 25 s). Everything else is that config's.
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
        base_ahead: true
        fade_m: 0.3
  env_kwargs:
    reference: 'random_envelope_top'
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error', 'reference_ahead']

WMRTrack-v0: *wmrtrack
