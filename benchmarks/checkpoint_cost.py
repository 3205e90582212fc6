"""What a mid-job checkpoint costs: its size, and the time to take and write
it against the time of the training it protects.

    python -m benchmarks.checkpoint_cost [--task=insert4/g] [--runs=20]
        [--updates=3] [--methods=ppo,apgt_a0.5,ptf,ppo_smp]

Per method: trains `updates` updates of `runs` runs (PTF's replay then
holds what those updates stored, not its full 50,000 rows), then takes the
agent's, the envs' and the loop's state and writes it with `torch.save`,
as `launch.sweep.resume` does (median of 3). Prints the file's size, the
milliseconds, and their ratio to the mean time of one update's collection
and learning, measured in the same run.
"""

import os
import statistics
import tempfile
import time

from absl import app
from absl import flags
import torch

from agents import loop
from agents import train_state
from benchmarks import common

FLAGS = flags.FLAGS
flags.DEFINE_string('task', 'insert4/g', 'Target task.')
flags.DEFINE_integer('runs', 20, 'Runs batched in the job.')
flags.DEFINE_integer('updates', 3, 'Updates trained before the checkpoint.')
flags.DEFINE_list('methods', ['ppo', 'apgt_a0.5', 'ptf', 'ppo_smp'],
                  'Methods to measure.')


def measure(method, task, runs, updates):
  """(megabytes, seconds per checkpoint, seconds per update)."""
  architecture = 'smp' if method == 'ppo_smp' else None
  name = 'ppo' if method == 'ppo_smp' else method
  kwargs = {}
  if name.startswith('apgt') or name == 'ptf':
    from agents.sources import SourceModel  # pylint: disable=import-outside-toplevel
    import baselines  # pylint: disable=import-outside-toplevel
    venv, _, _ = common.build('ppo', task, 1)
    ids = ('reacher2/G1', 'reacher2/G2', 'reacher2/G3', 'reacher2/G4')
    kwargs['sources'] = [SourceModel(s, baselines.source_path(s),
                                     venv.state_spec.names,
                                     venv.action_spec.names) for s in ids]
  if name.startswith('apgt'):
    kwargs['alpha'] = float(name.split('_a')[1])
    name = 'apgt'
  venv, agent, config = common.build(name, task, runs, architecture, **kwargs)
  saved = {}
  marks = []

  def on_checkpoint(loop_state):
    marks.append(time.perf_counter())
    if len(marks) == updates:
      saved['loop'] = loop_state
      raise StopIteration

  start = time.perf_counter()
  try:
    # The paper's budget: the loop's log is sized by it.
    loop.train(agent, venv, runs, episodes=1000, on_checkpoint=on_checkpoint)
  except StopIteration:
    pass
  per_update = (marks[-1] - start) / len(marks)
  times, size = [], 0
  with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, 'job.pt')
    for _ in range(3):
      t = time.perf_counter()
      torch.save({'agent': agent.train_state(),
                  'env': train_state.encode(venv.get_state()),
                  'loop': saved['loop']()}, path)
      times.append(time.perf_counter() - t)
      size = os.path.getsize(path)
  del config
  return size / 2 ** 20, statistics.median(times), per_update


def main(argv):
  del argv
  print(f'{FLAGS.task}, {FLAGS.runs} runs, after {FLAGS.updates} updates')
  for method in FLAGS.methods:
    mb, seconds, per_update = measure(method, FLAGS.task, FLAGS.runs,
                                      FLAGS.updates)
    print(f'{method}: {mb:.1f} MB, {seconds * 1e3:.0f} ms a checkpoint '
          f'= {seconds / per_update:.3f} x one update '
          f'({per_update:.2f} s)', flush=True)


if __name__ == '__main__':
  app.run(main)
