# The MPC distilled onto the tuned Kanayama law fed the reference 0.2 s ahead (agents/configs/
# distill_mpc_kanayama_ahead.yml) on smooth references in both directions: reference "random_both", half
# forwards and half backwards at the training speeds (0.1 to 0.3 m/s). The student of that config never drove
# backwards in training and fell short of the MPC there, on validation and test cells alike (docs/deployment.md);
# the env seeds of the test cells stay held out. Everything else is that config's.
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
    reference: 'random_both'
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error', 'reference_ahead']

WMRTrack-v0: *wmrtrack
