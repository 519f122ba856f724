# The envelope's student (agents/configs/distill_mpc_kanayama_ahead_envelope.yml) trained with the top of the
# robot's speed range added: reference "random_envelope_top", a fifth each of the envelope's four kinds and a tenth
# each of random_top (|v_r| 0.30 to 0.36 m/s) forwards and backwards. The envelope's seeds 1 and 4 lost the robot on
# the fast validation references (0.32 to 0.36 m/s), which random_wide reaches only where its ripples align; the
# env seeds of the test and validation cells stay held out. Everything else is that config's.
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
        speed_frame: true
        base_ahead: true
  env_kwargs:
    reference: 'random_envelope_top'
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error', 'reference_ahead']

WMRTrack-v0: *wmrtrack
