# The MPC distilled into a network (agents/distill.py; wmr_gym.rl.distill): the student's env, residual base, frames
# and network. Its output is the kinematic feedforward (v_r cos theta_e, w_r) plus a learned correction, with full
# authority (scale 1), in the travel and speed frames, on the extra observations of the headline agents: the
# feedforward carries the reference's own speed, so the network only learns the MPC's feedback. A 64-64 tanh actor,
# the size whose fixed-point export fits the Cortex-M3's budget. The PPO entries are used when the student is
# fine-tuned (agents/train.py --init-from): a small learning rate and exploration, so that the first updates, with a
# critic that starts untrained, do not undo the imitation.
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
        controller: feedforward
        scale: [1.0, 1.0]
        travel_frame: true
        speed_frame: true
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
