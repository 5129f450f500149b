# PPO on CraneLift-v1, friction preset, with the load: as ppo_v1_friction.yaml, the policy and
# the value function also seeing the lift-off load estimator's reading of the lift so far
# (baselines/load_estimator.py: whether there is one, the mass and the centre-of-mass offset
# in X and Y, from the observations of 0.3-1.5 s; 4 elements appended to the observation,
# outside the residual wrapper, the base profile reading the env's observation only).
# Trained for 1.5 M steps: it ties the best fixed profile on the evaluation set (docs/agents.md,
# "Tried for the agents"); the committed friction agent is the one of ppo_v1_friction.yaml.
algo: ppo
policy: MlpPolicy
total_timesteps: 1500000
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
    # exploration around the base: std 0.14 x scale 0.3 = 4 % of full speed
    log_std_init: -2.0
# residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1)
residual: {baseline: tuned_v1_friction, scale: 0.3}
initial_action: 0.0
# the lift-off load estimator's reading appended to the observation (4 elements);
# load_estimate_symmetric: true would read it as the mean over the lift's four mirror
# images (closer to the true load on the validation lifts, 0.23 against 0.07 ms per call on
# one lift, docs/agents_v1/friction/liftoff_estimator/mirror.md; not used by this run)
load_estimate: default
tensorboard: false
progress_bar: false
