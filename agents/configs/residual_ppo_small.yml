# The residual agent with a small actor (16-16 tanh) for the microcontroller; the critic (64-64) is not exported.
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
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[16, 16], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        scale: [0.5, 0.05]
        fade_m: 0.05
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral']

WMRTrack-v0: *wmrtrack
