# residual_ppo_tuned_frames_fast trained on wider references, the supervisor's training-time mechanism (docs/safety.md):
# random references with |v_r| in 0.10-0.34 m/s (reference "random_wide"; the default draws 0.1-0.3 m/s) and turns up
# to 0.7 rad/s, so that the fast test references are no longer beyond every training draw. Everything else is
# agents/configs/residual_ppo_tuned_frames_fast.yml.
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
  learning_rate: !!float 3e-4
  target_kl: 0.02
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: smc_tuned
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']
    reference: random_wide

WMRTrack-v0: *wmrtrack
