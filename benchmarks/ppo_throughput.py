"""End-to-end PPO throughput: 20 batched seeds against SB3's PPO, one run.

    python -m benchmarks.ppo_throughput [--task=reacher3/g] [--num_seeds=20]

Measures, on the same machine in the same run:
- hetero-suite PPO: `num_seeds` runs in one process (stacked networks, one
  VectorEnv of num_seeds * num_envs sub-envs), default `PPOConfig`, for
  `--updates` updates; env steps/s summed over the runs, and peak memory
  (max RSS of this process);
- SB3's PPO (if stable-baselines3 is installed) on the same task through
  `hetero_suite.gym_compat` (shimmy), with one env and with 8 envs
  (`DummyVecEnv`), the same network sizes, rollout and epochs, for the same
  number of env steps as one of our runs; a single run, as SB3 trains one
  seed per process;
and prints steps/s and the ratio. A benchmark, never a test.
"""

import resource
import time

from absl import app
from absl import flags

from benchmarks import common

_TASK = flags.DEFINE_string('task', 'reacher3/g', 'domain/task.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 20, 'Batched runs.')
_UPDATES = flags.DEFINE_integer('updates', 5, 'PPO updates to time.')


def ours(task_id, num_seeds, updates):
  venv, agent, config = common.build('ppo', task_id, num_seeds)
  steps = updates * config.rollout_length
  start = time.perf_counter()
  common.train_steps(agent, venv, num_seeds, steps, config)
  elapsed = time.perf_counter() - start
  per_run = steps * config.num_envs
  return per_run * num_seeds / elapsed, per_run, config


def sb3(task_id, num_envs, total_steps, config):
  from stable_baselines3 import PPO  # pylint: disable=import-outside-toplevel
  from stable_baselines3.common.vec_env import DummyVecEnv  # pylint: disable=import-outside-toplevel
  import torch  # pylint: disable=import-outside-toplevel
  from hetero_suite import gym_compat  # pylint: disable=import-outside-toplevel
  domain, task = task_id.split('/')
  env = DummyVecEnv([lambda: gym_compat.make(domain, task)] * num_envs)
  model = PPO(
      'MlpPolicy', env, learning_rate=config.learning_rate,
      n_steps=config.rollout_length, batch_size=(
          config.rollout_length * num_envs // config.num_minibatches),
      n_epochs=config.update_epochs, gamma=config.gamma,
      gae_lambda=config.gae_lambda, clip_range=config.clip_coef,
      ent_coef=config.ent_coef, vf_coef=config.vf_coef,
      max_grad_norm=config.max_grad_norm, device='cpu', seed=0,
      policy_kwargs={'net_arch': {'pi': [64, 64], 'vf': [64, 64]},
                     'activation_fn': torch.nn.ReLU})
  start = time.perf_counter()
  model.learn(total_timesteps=total_steps)
  return total_steps / (time.perf_counter() - start)


def main(argv):
  del argv
  rate, per_run, config = ours(_TASK.value, _NUM_SEEDS.value, _UPDATES.value)
  peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
  print(f'task {_TASK.value}; {_NUM_SEEDS.value} seeds x {config.num_envs} '
        f'envs, {_UPDATES.value} updates of {config.rollout_length} steps')
  print('| agent | env steps/s | ratio to SB3 (1 env) |')
  print('|---|---:|---:|')
  try:
    import stable_baselines3  # noqa: F401  pylint: disable=import-outside-toplevel,unused-import
  except ImportError:
    print(f'| hetero-suite PPO, {_NUM_SEEDS.value} seeds | {rate:,.0f} | '
          '(SB3 not installed) |')
    print(f'peak memory (max RSS): {peak_mb:,.0f} MB')
    return
  sb3_one = sb3(_TASK.value, 1, per_run, config)
  sb3_eight = sb3(_TASK.value, 8, per_run, config)
  print(f'| hetero-suite PPO, {_NUM_SEEDS.value} seeds batched | {rate:,.0f} '
        f'| {rate / sb3_one:.1f}x |')
  print(f'| SB3 PPO, 1 env | {sb3_one:,.0f} | 1.0x |')
  print(f'| SB3 PPO, 8 envs (DummyVecEnv) | {sb3_eight:,.0f} | '
        f'{sb3_eight / sb3_one:.1f}x |')
  print(f'peak memory of our {_NUM_SEEDS.value} seeds (max RSS of the process'
        f' before SB3 ran): {peak_mb:,.0f} MB')


if __name__ == '__main__':
  app.run(main)
