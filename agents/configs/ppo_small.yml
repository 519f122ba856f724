# A small actor (16-16 tanh) for the microcontroller: the critic (64-64) is not exported. rl-zoo3 format.
# (agents/train.py reads the same file)
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[16, 16], vf=[64, 64]))"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
