# Plain PPO (agents/configs/ppo.yml) in the faster setup of the headline agents' *_fast_3m configs: 128 robots x 64
# steps, minibatches of 1,024, at a budget of 3 M environment steps, the budget those configs are compared at
# (docs/results.md, "Training speed": plain PPO's learning curve was still rising at 1 M steps).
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
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
