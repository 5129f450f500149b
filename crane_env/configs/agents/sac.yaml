# SAC on CraneLift-v0 (native SB3 VecEnv, VecNormalize on observations and rewards).
# Throughput: 16 envs, one vector step (16 transitions) per 2 gradient steps (~130-300
# steps/s on 1-2 shared CPU cores: 300k steps in 8-13 min).
algo: sac
policy: MlpPolicy
# the committed agent: 300000 steps, then `--resume ... --total-timesteps 800000` (docs/agents.md)
total_timesteps: 800000
torch_threads: 1
env:
  num_envs: 16
  # friction, contact and time weights as in configs/agents/ppo.yaml, but a dense progress
  # reward (5 per m) and a smaller success bonus: with the sparse PPO reward the critic never
  # learned that hoisting pays and the actor collapsed to lowering (see docs/agents.md)
  reward_weights:
    friction: 5.0
    contact: 25.0
    energy: 0.0
    progress: 5.0
    time: 0.08
    success: 10.0
    failure: 40.0
normalize:
  norm_obs: true
  # raw rewards: normalised per-step rewards are ~1e-3, so SAC's entropy bonus swamped them
  # and the policy stayed random (no lift) in the first tries
  norm_reward: false
  clip_obs: 10.0
  clip_reward: 10.0
eval:
  num_scenarios: 32
  seed: 900000
  freq: 20000
checkpoint:
  freq: 50000
  save_replay_buffer: true
hyperparams:
  buffer_size: 300000
  learning_starts: 0
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  learning_rate: 3.0e-4
  ent_coef: auto_0.02
  policy_kwargs:
    net_arch: [256, 256]
    activation_fn: relu
# residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1); the
# base is the tuned baseline (its parameters are recorded in the run), and the fresh policy
# starts at a zero correction, so training starts from the best tuned profile's behaviour
residual: {baseline: tuned, scale: 0.5}
initial_action: 0.0
# replay-buffer warm-up with noisy corrections around the base instead of uniform random
# actions (which, without a base, never lift the box: the critic then learns that nothing
# works and the actor lowers)
prefill: {steps: 8000, action: 0.0, sigma: 0.3}
tensorboard: true
progress_bar: true
