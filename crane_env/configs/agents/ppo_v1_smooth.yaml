# PPO on CraneLift-v1, smooth preset: a residual on the best fixed v1 profile of the smooth
# preset (baselines/tuned_v1.json; its parameters are recorded in the run), observing the
# container's lateral state, the contact state and the ship's motion (observe_ship: full).
# Plain YAML only: the activation function is a name, the learning-rate schedule a mapping.
# The time weight is raised from the preset's 0.2 to 1 per s: the targets allow at most 1.05 x
# the full-speed lift time, and the preset's cost falls as the lift slows.
algo: ppo
policy: MlpPolicy
total_timesteps: 1500000
torch_threads: 1
env:
  id: CraneLift-v1
  num_envs: 32
  reward_preset: smooth
  reward_weights: {time: 1.0}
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
  batch_size: 4096
  n_epochs: 10
  learning_rate: {schedule: linear, initial: 3.0e-4, final: 0.0}
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
    # exploration around the base: std 0.14 x scale 0.3 = 4 % of full speed
    log_std_init: -2.0
# residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1)
residual: {baseline: tuned_v1_smooth, scale: 0.3}
initial_action: 0.0
tensorboard: false
progress_bar: false
