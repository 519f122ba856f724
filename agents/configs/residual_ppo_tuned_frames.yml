# Residual PPO on the tuned SMC in the travel and speed frames (issue #15): agents/configs/ppo_feedforward_speed.yml
# with the tuned SMC (wmr_gym/controllers/tuned_gains.json, recorded in each run's manifest) in place of the
# kinematic feedforward as the base. The agent keeps the feedforward agent's full authority over both components
# (scale 1) and its two structural priors, and there is no fade: it may change the tuned SMC's steady state as well
# as its transient. With a zero action the robot runs the tuned SMC exactly. Against the feedforward agent's config,
# a smaller initial exploration noise (log_std_init -2: std 0.14 instead of 0.37, since the base already tracks) and
# PPO's early stop of an update at an approximate KL of 0.02 (target_kl), which keep the policy in the tuned SMC's
# basin: with scale 1, the feedforward agent's noise and no KL limit the residual left it and fell below its base
# for most of training (benchmarks/results/residual_attempts/, pilots G-I, chosen on the validation set and on
# pilot seeds, not the test set).
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 3e-4
  target_kl: 0.02
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: smc_tuned
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
