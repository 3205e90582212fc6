"""Torch threads for the batched networks: one against torch's default.

    python -m benchmarks.threads [--episodes=60]

Runs docs/agents.md's PPO snippet (PPO, 20 seeds x 8 envs, reacher3/g) in a
fresh process per setting, with HETERO_SUITE_TORCH_THREADS=1 (the library's
default) and =0 (torch's own default, one thread per core), and prints the
wall times and their ratio. `agents` sets one thread on import because these
small networks lose more to thread hand-offs than they gain.
"""

import os
import subprocess
import sys

from absl import app
from absl import flags

_EPISODES = flags.DEFINE_integer('episodes', 60, 'Learning episodes per run.')

_SNIPPET = '''
import time, torch
import agents, hetero_suite
from agents import loop
seeds = range(20)
venv = hetero_suite.VectorEnv.for_seeds('reacher3', 'g', seeds, envs_per_seed=8)
info = agents.TaskInfo('reacher3/g', venv.state_spec.names, venv.action_spec.names)
agent = agents.make('ppo', info, seeds)
start = time.perf_counter()
loop.train(agent, venv, num_seeds=20, episodes={episodes})
print(torch.get_num_threads(), time.perf_counter() - start)
'''


def _run(threads, episodes):
  env = dict(os.environ, HETERO_SUITE_TORCH_THREADS=str(threads),
             MUJOCO_GL=os.environ.get('MUJOCO_GL', 'egl'))
  out = subprocess.run([sys.executable, '-c',
                        _SNIPPET.format(episodes=episodes)],
                       capture_output=True, text=True, env=env, check=True)
  n, seconds = out.stdout.split()[-2:]
  return int(n), float(seconds)


def main(argv):
  del argv
  one = _run(1, _EPISODES.value)
  default = _run(0, _EPISODES.value)
  print(f'PPO, 20 seeds x 8 envs, reacher3/g, {_EPISODES.value} episodes')
  print('| torch threads | seconds | ratio to 1 thread |')
  print('|---:|---:|---:|')
  for n, seconds in (one, default):
    print(f'| {n} | {seconds:.1f} | {seconds / one[1]:.2f}x |')


if __name__ == '__main__':
  app.run(main)
