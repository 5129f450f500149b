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
    family: s_curve
    params:
      v_max: 0.999309004042357
      accel: 0.9582722558951549
      jerk: 0.3455807133281659
  tensorboard: false
  progress_bar: false
env_kwargs:
  num_envs: 32
  id: CraneLift-v1
  reward_preset: smooth
  observe_ship: full
eval_scenarios:
  num: 64
  seed: 900000
git_revision: 9b43ee78a6b6493e5ae0dcbcde9f5faec40508a2
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-16T20:12:14'
resumed_from: null
resumed_at_timesteps: null
num_timesteps: 1507328
wall_time_s: 426.8
finished: '2026-12-16T20:19:21'
steps_per_s: 3531.7
interrupted: false
exported: best
