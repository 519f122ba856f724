# SAC, rl-zoo3 format (agents/train.py --algo sac reads the same file). Sized for the sweep's 1 M-step budget on one
# CPU core: 16 robots collect 16 transitions per vector step and the agent takes one gradient step after each, so
# 62.5k updates in 1 M steps (a trial with two gradient steps learnt, 915 validation return at 700k steps, but cost
# twice the time); gamma 0.99, the usual horizon for SAC.
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.99
  tau: 0.01
  train_freq: 1
  gradient_steps: 1
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
