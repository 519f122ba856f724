# SAC, rl-zoo3 format (agents/train.py --algo sac reads the same file). 16 robots collect 16 transitions per vector
# step and the agent takes one gradient step after each (one per 16 transitions). With 4 gradient steps two SAC
# trials beside the PPO sweep reached 100k steps in 25 minutes (validation return 92.5 and 86.5, the PPO seeds' 92.8
# at the same step), so a 1 M-step seed took hours on this 2-core machine; one step per vector step brings a seed to
# about 12 minutes of training alone (26k steps in 18 s, two trials at once) at the same environment budget as PPO.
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
