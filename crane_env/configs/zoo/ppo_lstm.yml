# rl-baselines3-zoo hyperparameters for CraneLift (sb3-contrib's RecurrentPPO; docs/agents.md):
#   python -m rl_zoo3.train --algo ppo_lstm --env CraneLift-v0 --gym-packages crane_env \
#       --conf-file crane_env/configs/zoo/ppo_lstm.yml
# ppo.yml's values with an LSTM in front of the policy and value heads (the wall contacts and
# the ship's phase are partly hidden in v0's observation: a memory can infer them).
CraneLift-v0: &ppo_lstm
  policy: 'MlpLstmPolicy'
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
  policy_kwargs: "dict(log_std_init=-2.0, net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.Tanh, lstm_hidden_size=64, enable_critic_lstm=True)"

CraneLift-v1:
  <<: *ppo_lstm
