# SAC at four times the shipped update ratio: 4 gradient steps per vector step of 16 robots (one per 4 transitions,
# against one per 16 in agents/configs/sac.yml), with fused Adam (the same update, 1.1 x faster a gradient step;
# docs/usage.md). Everything else is sac.yml's: the same 1 M environment steps, inputs, network and exploration.
# The standard ratio of one gradient step per transition would take about 2 h a seed here (6.7 to 7.5 ms a gradient
# step, `python benchmarks/bench_training.py --gradient-step`); this ratio is the closest the machine allows for five
# seeds, 32 to 37 minutes a seed two at a time. A four-seed pilot of the same settings: docs/results.md.
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.995
  tau: 0.01
  train_freq: 1
  gradient_steps: 4
  fused_optimizer: true
  use_sde: True
  ent_coef: 'auto_0.1'
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
