# agents/configs/distill_mpc_kanayama_ahead_envelope.yml without the speed frame: the network sees the reference's
# absolute speed, which the speed frame divides out, in case the envelope's faster references (to 0.34 m/s, where
# the motors do not rescale) need it. Tried on seed 0 (docs/deployment.md): worse on the fast and the tight
# references, so not run further.
WMRTrackRandom-v0: &wmrtrack
  n_envs: 128
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: !!float 5e-5
  target_kl: 0.01
  clip_range: 0.1
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-3.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: kanayama_tuned
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: false
        base_ahead: true
  env_kwargs:
    reference: 'random_envelope'
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error', 'reference_ahead']

WMRTrack-v0: *wmrtrack
