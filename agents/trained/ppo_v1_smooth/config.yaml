algo: ppo
seed: 0
train_env_seed: 1000000
config_path: crane_env/configs/agents/ppo_v1_smooth.yaml
config:
  algo: ppo
  policy: MlpPolicy
  total_timesteps: 1500000
  torch_threads: 1
  env:
    num_envs: 32
    id: CraneLift-v1
    reward_preset: smooth
    reward_weights: &id001
      time: 1.0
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
    baseline: tuned_v1_smooth
    scale: 0.3
    family: linear_ramp
    params:
      v_max: 0.9989309127351188
      t_ramp: 1.6659784966521625
  tensorboard: false
  progress_bar: false
env_kwargs:
  num_envs: 32
  id: CraneLift-v1
  reward_preset: smooth
  reward_weights: *id001
  observe_ship: full
eval_scenarios:
  num: 64
  seed: 900000
git_revision: 84ddce11c790c4bc805ac308338b58bdb96abf02
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-16T22:31:31'
resumed_from: null
resumed_at_timesteps: null
num_timesteps: 1507328
wall_time_s: 704.1
finished: '2026-12-16T22:43:15'
steps_per_s: 2140.8
interrupted: false
exported: best
