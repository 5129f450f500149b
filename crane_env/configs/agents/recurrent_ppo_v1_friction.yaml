# RecurrentPPO (sb3-contrib) on CraneLift-v1, friction preset, with memory: as
# ppo_v1_friction.yaml, but the policy and the value function each read the observations
# through an LSTM, restarted at every lift, instead of the current observation alone; a
# residual on the current best fixed profile (tuned_v1_friction).
algo: recurrent_ppo
policy: MlpLstmPolicy
total_timesteps: 1000000
torch_threads: 1
env:
  id: CraneLift-v1
  num_envs: 32
  reward_preset: friction
  observe_ship: full
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
  clip_reward: 10.0
eval:
  num_scenarios: 64
  seed: 900000
  freq: 250000
checkpoint:
  freq: 500000
  save_replay_buffer: false
hyperparams:
  n_steps: 512
  batch_size: 4096  # steps per minibatch (RecurrentPPO cuts the rollouts into sequences)
  n_epochs: 10
  learning_rate: {schedule: linear, initial: 3.0e-4, final: 0.0}
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64], vf: [64]}
    # one LSTM layer of 64 for the policy, another for the value function, before the MLPs
    lstm_hidden_size: 64
    n_lstm_layers: 1
    shared_lstm: false
    enable_critic_lstm: true
    activation_fn: tanh
    # exploration around the base: std 0.14 x scale 0.3 = 4 % of full speed
    log_std_init: -2.0
# residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1)
residual: {baseline: tuned_v1_friction, scale: 0.3}
initial_action: 0.0
tensorboard: false
progress_bar: false
