# Residual PPO on the tuned SMC (issue #15): the base is the SMC with the gains baselines/tune.py found on the
# validation set (wmr_gym/controllers/tuned_gains.json, recorded in each run's manifest), so the agent starts from
# the stronger classical law the comparison holds it to. The correction fades linearly from 5 cm of position error
# down to 1 cm and is zero below it (fade_start_m): there the tuned SMC acts alone, and the residual, which learns the
# transient, cannot move the steady state (with the fade reaching zero only at the reference, residual_ppo_fine
# kept 0.93 of the SMC's steady-state score). Everything else is agents/configs/residual_ppo_fine.yml.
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
        controller: smc_tuned
        scale: [0.5, 0.05]
        fade_m: 0.05
        fade_start_m: 0.01
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
