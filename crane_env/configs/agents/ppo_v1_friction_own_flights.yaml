# PPO on CraneLift-v1, friction preset, fine-tuning the residual student fitted on the
# policy-improvement teacher's labels of the student's own flights (DAgger at beta 0:
# docs/agents_v1/friction/own_flights/r7all_res_silu, its distilled.pt's digest recorded in
# the run), the policy and the value function seeing the observation and the lift-off load
# estimator's reading, as the student does. Otherwise configs/agents/ppo_v1_friction_student.yaml
# (residual scale 0.15: it refines the student's corrections).
algo: ppo
policy: MlpPolicy
total_timesteps: 3000000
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
    # exploration around the base: std 0.14 x scale 0.15 = 2 % of full speed
    log_std_init: -2.0
# residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1)
residual: {baseline: docs/agents_v1/friction/own_flights/r7all_res_silu, scale: 0.15}
initial_action: 0.0
load_estimate: default
tensorboard: false
progress_bar: false
