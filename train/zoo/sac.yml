# rl-zoo3 hyperparameters (SAC) for the reach ids: task-space control at the RL tolerance,
# the settings of `jacobian-ik train-reach --algo sac` (jacobian_ik.train.reach_training;
# tests/test_zoo.py checks that the two agree and trains with this file). rl-zoo3 2.9.2 gives a
# file's env_kwargs to the training envs only, so pass the same settings as --eval-env-kwargs:
#   python -m rl_zoo3.train --algo sac --env jacobian_ik/Reach-Puma-v0 \
#       --gym-packages jacobian_ik.envs --conf-file train/zoo/sac.yml \
#       --eval-env-kwargs control:"'task'" tolerance:"'rl'" max_episode_steps:50
default: &default
  n_timesteps: !!float 5e4
  policy: 'MlpPolicy'
  n_envs: 4
  normalize: "{'norm_obs': True, 'norm_reward': True, 'gamma': 0.8}"
  learning_starts: 1000
  learning_rate: !!float 1e-3
  gamma: 0.8
  batch_size: 256
  policy_kwargs: "dict(net_arch=[64, 64])"

jacobian_ik/Reach-Planar3-v0:
  <<: *default
  env_kwargs:
    control: task
    controller: levenberg
    tolerance: rl
    max_episode_steps: 100

jacobian_ik/Reach-Planar4-v0:
  <<: *default
  env_kwargs:
    control: task
    controller: levenberg
    tolerance: rl
    max_episode_steps: 150

jacobian_ik/Reach-Scara-v0:
  <<: *default
  env_kwargs:
    control: task
    controller: levenberg
    tolerance: rl
    max_episode_steps: 100

jacobian_ik/Reach-Puma-v0:
  <<: *default
  env_kwargs:
    control: task
    controller: levenberg
    tolerance: rl
    max_episode_steps: 50
