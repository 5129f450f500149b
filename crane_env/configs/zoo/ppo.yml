# rl-baselines3-zoo hyperparameters for CraneLift (crane_env/configs/zoo/, docs/agents.md,
# "rl-baselines3-zoo"):
#   python -m rl_zoo3.train --algo ppo --env CraneLift-v0 --gym-packages crane_env \
#       --conf-file crane_env/configs/zoo/ppo.yml
# The values are those of crane-env train's configs/agents/ppo.yaml (without its reward
# shaping, which the zoo passes with --env-kwargs, see docs/agents.md).
CraneLift-v0: &ppo
  policy: 'MlpPolicy'
  n_envs: 32
  n_timesteps: !!float 3e6
  normalize: "{'norm_obs': True, 'norm_reward': True, 'clip_obs': 10.0, 'clip_reward': 10.0}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: lin_1e-4
  gamma: 0.999
  gae_lambda: 0.98
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[64, 64], vf=[64, 64]), activation_fn=nn.Tanh)"

CraneLift-v1:
  <<: *ppo
