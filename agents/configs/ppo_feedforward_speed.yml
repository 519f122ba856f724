# agents/configs/ppo_feedforward.yml with a third structural prior, the speed frame (wmr_gym.envs.observation.SPEED_FRAME):
# speeds divided and time integrals multiplied by k = |v_r| / 0.2 m/s, the action multiplied by k, so that every
# reference looks to the agent like one at 0.2 m/s with its curvature (the kinematics are the same at any speed with
# time rescaled; the motors are not). Training draws |v_r| in [0.1, 0.3] m/s; the faster test references (0.32-0.36)
# then look like the training draws, and the tight turn (w_r/k = 2 rad/s) like the sharpest of them. The rest, from
# agents/configs/ppo_feedforward.yml:
# - the kinematic feedforward (v_r cos theta_e, w_r; wmr_gym.controllers.FeedforwardController) is added to the
#   agent's action, with the agent's full authority over both components (scale 1): the network learns the feedback,
#   not the reference's own speed;
# - the travel frame (wmr_gym.envs.observation.TRAVEL_FRAME): where v_r < 0 the agent observes and acts with the robot's
#   front and back exchanged, so driving backwards is driving forwards to it. Training references never drive
#   backwards (v_r in [0.1, 0.3] m/s), so this prior is what carries the agent to the reversed test references,
#   as the paper's surface (27) carries the SMC there.
# It runs through the residual wrapper (agents/train.py --residual), with no fade.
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
