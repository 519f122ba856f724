# The envelope-with-top-speeds student (distill_mpc_kanayama_ahead_envelope_top.yml) fed the reference 0.5 s and
# 1 s ahead as well (the "reference_preview" feature): the MPC it imitates plans 1.5 s ahead, and cut to a 0.5 s
# horizon the MPC itself tracks the random references 6 % worse (docs/deployment.md), so a student that sees 0.2 s
# ahead cannot know what its expert is planning for. Everything else is that config's: random_envelope_top, the
# tuned Kanayama law fed the reference 0.2 s ahead as the base, the travel and speed frames, a 64-64 network.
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
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error', 'reference_preview', 'reference_ahead']

WMRTrack-v0: *wmrtrack
