algo: ppo
seed: 1
train_env_seed: 1001000
config_path: configs/agents/ppo_v1_friction_student.yaml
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
    baseline: docs/agents_v1/friction/dagger_liftoff/student
    scale: 0.15
    family: distilled
    params: {}
    student_sha256: c65b4fc050e9e9ab96009e15e911c0afa6dc16299d28d36172db45ad0a7fa762
  frame_stack: null
  load_estimate: default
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
git_revision: cb77100584cbd85930d1e0114ce9f80f50b5d676
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-22T11:14:53'
resumed_from: null
resumed_at_timesteps: null
load_estimate_sha256: c0848a6c40d7d0398371239dbc53f6a27fe5515a6efa2493b3e80bd8807f5f6d
num_timesteps: 3014656
wall_time_s: 1211.0
finished: '2026-12-22T11:35:04'
steps_per_s: 2489.3
interrupted: false
exported: final
