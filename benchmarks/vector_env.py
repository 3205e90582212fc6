"""Control steps per second of VectorEnv against its references, in one run.

    python -m benchmarks.vector_env [--task=insert4/g] [--num_envs=1,16,64,256]

For each batch size it measures, on the same machine in the same run:
- `dm_control env`: one `hetero_suite.load` env stepped in a Python loop
  (the per-step cost does not depend on the batch size: measured once);
- `raw mj_step`: a bare loop of `mujoco.mj_step(model, data, n_sub_steps)`
  over as many MjData, the same physics with no task logic at all;
- `VectorEnv`: `hetero_suite.VectorEnv.step`, observations, rewards,
  terminations and auto-resets included;
and prints a table of control steps per second and the VectorEnv's ratios to
both references. Random actions; a benchmark, never a test.
"""

import time

from absl import app
from absl import flags
import mujoco
import numpy as np

import hetero_suite
# dm_control before absl parses the flags, so that its import-time INFO
# lines stay out of the output (the package loads it on first use).
import hetero_suite.registry  # noqa: F401  pylint: disable=unused-import

_TASK = flags.DEFINE_string('task', 'insert4/g', 'domain/task to step.')
_NUM_ENVS = flags.DEFINE_list('num_envs', ['1', '16', '64', '256'],
                              'Batch sizes.')
_SECONDS = flags.DEFINE_float('seconds', 2.0,
                              'Approximate time per measurement.')


def _rate(step_fn, steps_per_call):
  """Control steps per second of `step_fn`, timed for about --seconds."""
  step_fn()  # Warm up.
  calls, start = 0, time.perf_counter()
  while True:
    step_fn()
    calls += 1
    elapsed = time.perf_counter() - start
    if elapsed > _SECONDS.value:
      return calls * steps_per_call / elapsed


def dm_control_rate(domain, task):
  env = hetero_suite.load(domain, task, task_kwargs={'random': 0})
  env.reset()
  actions = np.random.RandomState(0).uniform(-1, 1, (1000,) + env.action_spec(
  ).shape)
  counter = iter(range(10**12))

  def step():
    for _ in range(100):
      env.step(actions[next(counter) % 1000])
  return _rate(step, 100)


def raw_rate(domain, task, num_envs, n_sub_steps):
  env = hetero_suite.load(domain, task, task_kwargs={'random': 0})
  env.reset()
  model = env.physics.model.ptr
  datas = [mujoco.MjData(model) for _ in range(num_envs)]
  for d in datas:
    d.qpos[:] = env.physics.data.qpos
    mujoco.mj_forward(model, d)
  actions = np.random.RandomState(0).uniform(-1, 1, (num_envs, model.nu))

  def step():
    for d, a in zip(datas, actions, strict=True):
      d.ctrl[:] = a
      mujoco.mj_step(model, d, n_sub_steps)
  return _rate(step, num_envs)


def vector_rate(domain, task, num_envs):
  venv = hetero_suite.VectorEnv(domain, task, num_envs, seed=0)
  venv.reset()
  actions = np.random.RandomState(0).uniform(
      -1, 1, (16, num_envs, venv.act_dim))
  counter = iter(range(10**12))
  return _rate(lambda: venv.step(actions[next(counter) % 16]), num_envs), venv


def main(argv):
  del argv
  domain, task = _TASK.value.split('/')
  dm_rate = dm_control_rate(domain, task)
  print(f'task {domain}/{task}; control steps per second '
        f'(dm_control env, one env: {dm_rate:,.0f})')
  print('| num_envs | dm_control env | raw mj_step loop | VectorEnv | '
        'VectorEnv / dm_control | VectorEnv / raw |')
  print('|---:|---:|---:|---:|---:|---:|')
  for num_envs in map(int, _NUM_ENVS.value):
    vec, venv = vector_rate(domain, task, num_envs)
    raw = raw_rate(domain, task, num_envs,
                   venv._n_sub_steps)  # pylint: disable=protected-access
    print(f'| {num_envs} | {dm_rate:,.0f} | {raw:,.0f} | {vec:,.0f} | '
          f'{vec / dm_rate:.1f}x | {vec / raw:.2f}x |', flush=True)


if __name__ == '__main__':
  app.run(main)
