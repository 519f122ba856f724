WMRTrackRandom-v0: &wmrtrack
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  gamma: 0.995
  tau: 0.01
  train_freq: 4
  gradient_steps: 4
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[64, 64])"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
