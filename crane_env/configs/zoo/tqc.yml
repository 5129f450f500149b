# rl-baselines3-zoo hyperparameters for CraneLift (sb3-contrib's TQC; docs/agents.md):
#   python -m rl_zoo3.train --algo tqc --env CraneLift-v0 --gym-packages crane_env \
#       --conf-file crane_env/configs/zoo/tqc.yml
# SAC's values (sac.yml) with TQC's quantile critics.
CraneLift-v0: &tqc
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[256, 256], n_critics=2, n_quantiles=25)"

CraneLift-v1:
  <<: *tqc
