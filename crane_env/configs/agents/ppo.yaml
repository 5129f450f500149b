# PPO on CraneLift-v0 (native SB3 VecEnv, VecNormalize on observations and rewards).
# Plain YAML only: the activation function is a name, the learning-rate schedule a mapping.
# One entry per env id or variant, as rl-zoo's files (crane-env train --entry NAME; default
# CraneLift-v0); the variants share the values through YAML anchors (a merge key `<<` merges
# one level, so each nested section has its own anchor).
CraneLift-v0: &ppo
  algo: ppo
  policy: MlpPolicy
  total_timesteps: 3000000
  torch_threads: 1
  env: &ppo_env
    num_envs: 32
    # reward shaping (see docs/agents.md): friction 50x the default (5 per kJ), the sampled
    # wall impulse 25x; time 0.08 per step = 0.8 per s, so 1 s of lift time costs as much as
    # 0.16 kJ of friction (the target allows a lift at most 5 % (~0.8 s) longer than the
    # tuned baseline's); the motor-energy term is dropped (it is m g h, not reducible, and
    # cancelled most of the progress reward); success 40 so that stalling (0.08 x 400 steps
    # = 32) never pays
    reward_weights:
      friction: 5.0
      contact: 25.0
      energy: 0.0
      progress: 0.0
      time: 0.08
      success: 40.0
      failure: 40.0
  normalize:
    norm_obs: true
    norm_reward: true
    clip_obs: 10.0
    clip_reward: 10.0
  eval: &ppo_eval
    num_scenarios: 32
    seed: 900000
    freq: 100000
  checkpoint: &ppo_checkpoint
    freq: 250000
    save_replay_buffer: false
  hyperparams: &ppo_hyperparams
    n_steps: 256
    batch_size: 1024
    n_epochs: 5
    learning_rate: {schedule: linear, initial: 1.0e-4, final: 0.0}
    gamma: 0.999
    gae_lambda: 0.98
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs:
      net_arch: {pi: [64, 64], vf: [64, 64]}
      activation_fn: tanh
      # small exploration around the base: std 0.14 x scale 0.5 = 7 % of full speed
      log_std_init: -2.0
  # residual RL: the applied speed reference is clip(base(obs) + scale * action, -1, 1); the
  # base is the tuned baseline (its parameters are recorded in the run), and the fresh policy
  # starts at a zero correction, so training starts from the best tuned profile's behaviour
  residual: {baseline: tuned, scale: 0.5}
  initial_action: 0.0
  tensorboard: true
  progress_bar: true

# Experiment (docs/agents.md), the committed PPO agent: 4x the rollout (32 envs x 1024 steps
# per update: less gradient noise from the chaotic friction), 10 epochs, 64 evaluation lifts.
# Otherwise the entry above. (Was configs/agents/ppo_large_batch.yaml.)
CraneLift-v0-large-batch:
  <<: *ppo
  total_timesteps: 8000000
  eval:
    <<: *ppo_eval
    num_scenarios: 64
    freq: 250000
  checkpoint:
    <<: *ppo_checkpoint
    freq: 1000000
  hyperparams:
    <<: *ppo_hyperparams
    n_steps: 1024
    batch_size: 4096
    n_epochs: 10
