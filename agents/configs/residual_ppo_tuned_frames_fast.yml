# residual_ppo_tuned_frames in the faster setup of benchmarks/bench_training.py ("n128_s64_b1024_e10"): 128 robots of the native
# vector env, rollouts of 64 steps (8,192 transitions), minibatches of 1,024, 10 epochs, the learning rate unchanged:
# half the gradient steps per transition of agents/configs/residual_ppo_tuned_frames.yml (80 per 8,192 against 80 per 4,096),
# on twice the minibatch. Everything else is that config's. The pilots (seed 0, 1 M steps, validation return) and the
# five-seed check are in docs/results.md, "Training speed".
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
