algo: ppo
seed: 0
train_env_seed: 1000000
config_path: crane_env/configs/agents/ppo_v1_friction.yaml
config:
  algo: ppo
  policy: MlpPolicy
  total_timesteps: 3000000
  torch_threads: 1
  env:
    num_envs: 32
    id: CraneLift-v1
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
    learning_rate:
      schedule: linear
      initial: 0.0003
      final: 0.0
    gamma: 0.995
    gae_lambda: 0.95
    clip_range: 0.2
    ent_coef: 0.0
    vf_coef: 0.5
    max_grad_norm: 0.5
    policy_kwargs:
      net_arch:
        pi:
        - 64
        - 64
        vf:
        - 64
        - 64
      activation_fn: tanh
      log_std_init: -2.0
  initial_action: 0.0
  prefill: null
  residual:
    baseline: tuned_v1_friction
    scale: 0.3
    family: two_phase
    params:
      v_slow: 0.4385289502766696
      h_switch: 0.1413541732094362
      v_fast: 0.9767725031332545
      accel: 1.0945140457063878
      v_exit: 0.996212150999503
      h_exit: 6.58415688016442
  tensorboard: false
  progress_bar: false
env_kwargs:
  num_envs: 32
  id: CraneLift-v1
  reward_preset: friction
  observe_ship: full
eval_scenarios:
  num: 64
  seed: 900000
git_revision: cb5b1fced5a696415a5b60e8b23b1097d607f5d6
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-16T19:47:16'
resumed_from: null
resumed_at_timesteps: null
num_timesteps: 2066336
wall_time_s: 1473.3
finished: '2026-12-16T20:11:49'
steps_per_s: 1402.5
interrupted: true
exported: best
