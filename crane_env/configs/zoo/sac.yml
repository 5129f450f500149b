# rl-baselines3-zoo hyperparameters for CraneLift (docs/agents.md, "rl-baselines3-zoo"):
#   python -m rl_zoo3.train --algo sac --env CraneLift-v0 --gym-packages crane_env \
#       --conf-file crane_env/configs/zoo/sac.yml
# configs/agents/sac.yaml's values; its residual base and replay prefill are crane-env train's
# own (the zoo trains from scratch, with a random-action warm-up of learning_starts steps).
CraneLift-v0: &sac
  policy: 'MlpPolicy'
  n_envs: 16
  n_timesteps: !!float 8e5
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 300000
  learning_starts: 8000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  learning_rate: !!float 3e-4
  ent_coef: 'auto_0.02'
  policy_kwargs: "dict(net_arch=[256, 256])"

CraneLift-v1:
  <<: *sac
