# Residual PPO without the fade (the ablation of agents/legacy/residual_ppo_nofade): residual_ppo.yml with the
# fade_m line removed, so that the correction stays on at every distance from the reference.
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
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
