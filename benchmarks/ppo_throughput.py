"""End-to-end PPO throughput: 20 batched seeds against SB3's PPO, one run.

    python -m benchmarks.ppo_throughput [--task=reacher3/g] [--num_seeds=20] \
        [--launcher_episodes=1000]

Measures, on the same machine in the same run:
- hetero-suite PPO: `num_seeds` runs in one process (stacked networks, one
  VectorEnv of num_seeds * num_envs sub-envs), default `PPOConfig`, for
  `--updates` updates; env steps/s summed over the runs, and peak memory
  (max RSS of this process);
- the launcher path: `python -m launch.run` in a fresh process on the same
  task (PPO only, `num_seeds` runs, `--launcher_episodes` episodes each, a
  temporary workdir), from start-up to its report: every run's env steps
  over the command's wall time (0 skips it);
- SB3's PPO (if stable-baselines3 is installed) on the same task through
  `hetero_suite.gym_compat` (shimmy), with one env and with 8 envs
  (`DummyVecEnv`), the same network sizes, rollout and epochs, for the same
  number of env steps as one of our runs; a single run, as SB3 trains one
  seed per process;
and prints steps/s and the ratios to SB3. A benchmark, never a test.
"""

import glob
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

from absl import app
from absl import flags

from benchmarks import common

_TASK = flags.DEFINE_string('task', 'reacher3/g', 'domain/task.')
_NUM_SEEDS = flags.DEFINE_integer('num_seeds', 20, 'Batched runs.')
_UPDATES = flags.DEFINE_integer('updates', 5, 'PPO updates to time.')
_LAUNCHER_EPISODES = flags.DEFINE_integer(
    'launcher_episodes', 1000, 'Episodes per run of the launcher-path '
    'measurement (0: skip it).')


def ours(task_id, num_seeds, updates):
  venv, agent, config = common.build('ppo', task_id, num_seeds)
  steps = updates * config.rollout_length
  start = time.perf_counter()
  common.train_steps(agent, venv, num_seeds, steps, config)
  elapsed = time.perf_counter() - start
  per_run = steps * config.num_envs
  return per_run * num_seeds / elapsed, per_run, config


def launcher(task_id, num_seeds, episodes):
  """Env steps/s of `python -m launch.run`, start-up to report, and steps."""
  domain = task_id.split('/')[0]
  config = os.path.join(os.path.dirname(os.path.dirname(
      os.path.abspath(__file__))), 'configs', 'base.py')
  with tempfile.TemporaryDirectory() as workdir:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, '-m', 'launch.run', f'--config={config}',
         f'--config.name={domain}', f'--config.targets={task_id}',
         '--config.methods=ppo', f'--config.num_seeds={num_seeds}',
         f'--config.episodes={episodes}', f'--workdir={workdir}/wd'],
        check=True, capture_output=True, env=dict(os.environ,
                                                  MUJOCO_GL='egl'))
    elapsed = time.perf_counter() - start
    steps = 0
    for path in glob.glob(os.path.join(workdir, 'wd', 'runs', '*.json')):
      with open(path) as f:
        steps += sum(json.load(f)['env_steps'])
  return steps / elapsed, steps, elapsed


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
  rows = [(f'hetero-suite PPO, {_NUM_SEEDS.value} seeds batched (training '
           'loop)', rate)]
  if _LAUNCHER_EPISODES.value:
    end_to_end, steps, seconds = launcher(_TASK.value, _NUM_SEEDS.value,
                                          _LAUNCHER_EPISODES.value)
    rows.append((f'`launch.run`, {_NUM_SEEDS.value} runs x '
                 f'{_LAUNCHER_EPISODES.value} episodes, end to end '
                 f'({steps:,} steps in {seconds:.1f} s)', end_to_end))
  print(f'task {_TASK.value}; {_NUM_SEEDS.value} seeds x {config.num_envs} '
        f'envs, {_UPDATES.value} updates of {config.rollout_length} steps')
  try:
    import stable_baselines3  # noqa: F401  pylint: disable=import-outside-toplevel,unused-import
  except ImportError:
    print('| agent | env steps/s |')
    print('|---|---:|')
    for name, value in rows:
      print(f'| {name} | {value:,.0f} |')
    print('(SB3 not installed: pip install stable-baselines3)')
  else:
    sb3_one = sb3(_TASK.value, 1, per_run, config)
    sb3_eight = sb3(_TASK.value, 8, per_run, config)
    print('| agent | env steps/s | ratio to SB3 (1 env) | ratio to SB3 '
          '(8 envs) |')
    print('|---|---:|---:|---:|')
    rows += [('SB3 PPO, 1 env', sb3_one),
             ('SB3 PPO, 8 envs (DummyVecEnv)', sb3_eight)]
    for name, value in rows:
      print(f'| {name} | {value:,.0f} | {value / sb3_one:.1f}x | '
            f'{value / sb3_eight:.1f}x |')
  print(f'peak memory of our {_NUM_SEEDS.value} seeds (max RSS of the process'
        f' before SB3 ran): {peak_mb:,.0f} MB')


if __name__ == '__main__':
  app.run(main)
