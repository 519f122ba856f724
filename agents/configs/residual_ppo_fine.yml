# residual_ppo with the fine_error observation (tanh(x_e / 5 mm), tanh(y_e / 5 mm)): a training-time mechanism for the
# steady state (issue #15). Under the running normalisation 1 mm of x_e or y_e is 0.01-0.016 sigma; of the fine
# features it is about a fifth of their range. Everything else is agents/configs/residual_ppo.yml.
# Residual PPO: the agent's action is a correction added to the SMC's (at most 50 % of the linear-speed range and
# 5 % of the turn-rate range: the SMC's weakness is the speed it closes x_e with, eta2 = 0.1 m/s), fading out
# below 5 cm of position error so that the SMC's own steady state is kept.
# rl-zoo3 reads env_wrapper; agents/train.py --residual does the same on the native vector env.
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 3e6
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
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        scale: [0.5, 0.05]
        fade_m: 0.05
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
