algo: ppo
seed: 0
train_env_seed: 1000000
config_path: configs/agents/ppo_large_batch.yaml
config:
  algo: ppo
  policy: MlpPolicy
  total_timesteps: 8000000
  torch_threads: 1
  env:
    num_envs: 32
    reward_weights: &id001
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
  eval:
    num_scenarios: 64
    seed: 900000
    freq: 250000
  checkpoint:
    freq: 1000000
    save_replay_buffer: false
  hyperparams:
    n_steps: 1024
    batch_size: 4096
    n_epochs: 10
    learning_rate:
      schedule: linear
      initial: 0.0001
      final: 0.0
    gamma: 0.999
    gae_lambda: 0.98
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
    baseline: tuned
    scale: 0.5
    params:
      v_slow: 1.0
      h_switch: 1.33521
      v_fast: 1.0
      accel: 1.129536
      jerk: 19.038792
      v_exit: 1.0
      h_exit: 8.222293
  tensorboard: true
  progress_bar: true
env_kwargs:
  num_envs: 32
  reward_weights: *id001
eval_scenarios:
  num: 64
  seed: 900000
git_revision: 5bee62eadd22b984993bf892fdc616285a791371
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-16T04:30:56'
resumed_from: null
resumed_at_timesteps: null
num_timesteps: 8028160
wall_time_s: 1744.2
finished: '2026-12-16T05:00:01'
steps_per_s: 4586.7
exported: best
