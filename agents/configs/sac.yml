# SAC, rl-zoo3 format (agents/train.py --algo sac reads the same file). 16 robots collect 16 transitions per vector
# step and the agent takes one gradient step after each (one per 16 transitions), at PPO's gamma and with the
# observation of agents/configs/ppo_fine.yml (the fine_error features), so that it is compared with PPO at the same
# budget of 1 M environment steps and the same inputs; exploration by gSDE (state-dependent noise, smooth in time)
# with the entropy coefficient starting at 0.1. What was tried (validation return, WMRTrackRandom-v0 seeds
# 20000-20007; benchmarks/results/sac_attempts/):
# - 4 gradient steps per vector step, without fine_error, gamma 0.99: 92.5 and 86.5 at 100k steps (PPO's ten seeds 64-119),
#   but 25 minutes per 100k steps beside the PPO sweep, so hours per 1 M-step seed on this 2-core machine;
# - 1 gradient step per vector step (about 1,000 steps/s): 78 and 118 at 300k steps, where PPO's seeds had 534-863;
#   stopped.
# - 2 gradient steps, gamma 0.995, fine_error: 73.8 at 100k steps; at 156k its training episodes still ended lost
#   after 4.1 s on average (return 75.8) at 282 steps/s beside two PPO trials; stopped (a gradient step costs about
#   12 ms here: 25-30 minutes of a core per 1 M-step seed at this ratio);
# - 1 gradient step, gamma 0.995, fine_error: 70.1 at 100k; stopped;
# - the same with gSDE and ent_coef auto_0.1 (this file): 402.6 at 100k and 409.8 at 200k (PPO 64-119 and 317-600;
#   PPO with fine_error 79-108 and 396-590), training episodes 10.4 s long at 214k where the others were lost
#   after 4 s.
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
  gradient_steps: 1
  use_sde: True
  ent_coef: 'auto_0.1'
  learning_starts: 10000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    extra_observations: ['wheel_speeds', 'last_action', 'error_integral', 'fine_error']

WMRTrack-v0: *wmrtrack
