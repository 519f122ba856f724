# agents/configs/ppo_feedforward_speed_fast.yml at a budget of 3 M environment steps: the faster setup given about the wall time
# that the shipped config's 1 M steps take (benchmarks/bench_training.py; docs/results.md, "Training speed").
WMRTrackRandom-v0: &wmrtrack
  n_envs: 128
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: feedforward
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
