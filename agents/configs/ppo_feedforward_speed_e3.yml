# ppo_feedforward_speed in a faster setup ("n128_s32_b512_e3" of benchmarks/bench_training.py): 128 robots of the native
# vector env, rollouts of 32 steps (the same 4,096 transitions as agents/configs/ppo_feedforward_speed.yml), the same
# minibatches of 512, 3 epochs instead of 10 at twice the learning rate (6e-4): 24 gradient steps per rollout against
# 80, and a rollout cheaper per transition (more robots a step). Everything else is that config's. Pilots and the
# five-seed check are in docs/results.md, "Training speed".
WMRTrackRandom-v0: &wmrtrack
  n_envs: 128
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 32
  batch_size: 512
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 3
  ent_coef: 0.0
  learning_rate: !!float 6e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_wrapper:
    - wmr_gym.rl.residual.ResidualControl:
        controller: feedforward
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
