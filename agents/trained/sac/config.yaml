algo: sac
seed: 0
train_env_seed: 1000000
config_path: /work/main/configs/agents/sac.yaml
config:
  algo: sac
  policy: MlpPolicy
  total_timesteps: 800000
  torch_threads: 1
  env:
    num_envs: 16
    reward_weights: &id001
      friction: 5.0
      contact: 25.0
      energy: 0.0
      progress: 5.0
      time: 0.08
      success: 10.0
      failure: 40.0
  normalize:
    norm_obs: true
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
    learning_rate: 0.0003
    ent_coef: auto_0.02
    policy_kwargs:
      net_arch:
      - 256
      - 256
      activation_fn: relu
  initial_action: 0.0
  prefill:
    steps: 8000
    action: 0.0
    sigma: 0.3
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
  num_envs: 16
  reward_weights: *id001
eval_scenarios:
  num: 32
  seed: 900000
git_revision: 43da36a36c974673c68479337cf77c9dadc6e200
versions:
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
  gymnasium: 1.4.0
  numpy: 2.4.6
started: '2026-12-15T21:46:39'
resumed_from: runs/sac_b/checkpoints/rl_model_300000_steps.zip
resumed_at_timesteps: 300000
num_timesteps: 800000
wall_time_s: 848.7
finished: '2026-12-15T22:25:32'
steps_per_s: 589.2
exported: best
