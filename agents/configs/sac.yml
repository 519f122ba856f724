# SAC, rl-zoo3 format (agents/train.py --algo sac reads the same file). 16 robots collect 16 transitions per vector
# step and the agent takes two gradient steps after each (one per 8 transitions), at PPO's gamma and with the
# observation of agents/configs/ppo_fine.yml (the fine_error features), so that it is compared with PPO at the same
# budget of 1 M environment steps and the same inputs. What was tried (validation return, WMRTrackRandom-v0 seeds
# 20000-20007; benchmarks/results/sac_attempts/):
# - 4 gradient steps per vector step, without fine_error, gamma 0.99: 92.5 and 86.5 at 100k steps (PPO 85-110),
#   but 25 minutes per 100k steps beside the PPO sweep, so hours per 1 M-step seed on this 2-core machine;
# - 1 gradient step per vector step (about 1,000 steps/s): 78 and 118 at 300k steps, where PPO had 545-634;
#   stopped.
# - this file (2 gradient steps, gamma 0.995, fine_error): 73.8 at 100k steps; at 156k its training episodes still
#   ended lost after 4.1 s on average (return 75.8) at 282 steps/s beside two PPO trials; stopped. No SAC seed is
#   shipped: a gradient step costs about 12 ms here, so SAC at PPO's 1 M-step budget needs 25-30 minutes of a core
#   per seed at this update ratio and more at the ratios SAC is usually run with.
WMRTrackRandom-v0: &wmrtrack
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 3e-4
  buffer_size: 1000000
  batch_size: 256
  gamma: 0.995
  tau: 0.01
  train_freq: 1
  gradient_steps: 2
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
