"""What a row costs: every ranked method's time per 1,000 env steps, as a
ratio to MLP PPO measured in the same run.

    python -m benchmarks.cost [--tiers=paper,ladder] [--updates=2]
        [--rounds=2] [--methods=M,...] [--noreferences]
        [--out=baselines/cost/cost.json]

A job's wall time says little about a method's cost: the shipped rows were
made on several machines under several loads. This script runs a short
fixed slice of each method instead: on one target of each tier (`TARGETS`),
a cell's 20 runs batched as a sweep batches them, with the tier config's
sources and settings, for `--updates` collect-and-update iterations after
the agent is built (the build, which loads sources or a pretrained model, is
timed apart and left out). The methods run interleaved, all in this one
process on one core, for `--rounds` rounds: in each, every method's slice
right after a slice of MLP PPO, and its ratio that of its time per env step
to that PPO slice's, so that both see the same load. A method's ratio is
its median over the rounds; it is what the board's cost column shows
(`launch.leaderboard` reads `--out`).

The methods are every row of the shipped reference scores of each tier and
any named with `--methods`. No test asserts on the times.
"""

import json
import os
import time

from absl import app
from absl import flags
import numpy as np

os.environ.setdefault('MUJOCO_GL', 'egl')

import hetero_suite  # noqa: E402
from agents import loop  # noqa: E402
from configs import tier as tier_config  # noqa: E402
from hetero_suite import atomic  # noqa: E402
from launch.sweep import experiment as experiment_lib  # noqa: E402
from launch.sweep import jobs  # noqa: E402
from launch.scoring import board_rows  # noqa: E402
from launch.scoring import inputs as inputs_lib  # noqa: E402
from launch.sweep import workdir as workdir_lib  # noqa: E402

# One target per tier: the paper's main job's, and the ladder's first.
TARGETS = {'paper': 'insert4/g', 'ladder': 'insert5/g'}
DEFAULT_OUT = os.path.join('baselines', 'cost', 'cost.json')


def reference_methods(tier):
  """The methods of `tier`'s shipped reference rows, in the board's
  order of the inputs."""
  names = []
  for ref in board_rows.reference_inputs():
    path = inputs_lib.resolve_inputs([ref])[0]
    _, entries, _, _ = inputs_lib.load_input(path)
    names += [e['method'] for e in entries
              if board_rows.tier_of(e['target'], None) == tier]
  return list(dict.fromkeys(names))


def _slice(job, plain, updates):
  """(build seconds, slice seconds, env steps) of `updates` updates of
  `job`'s agent."""
  start = time.perf_counter()
  domain, task = job.target.split('/')
  venv = hetero_suite.VectorEnv.for_seeds(
      domain, task, job.seeds, plain['ppo']['num_envs'],
      task_kwargs={'time_limit': plain['time_limit']})
  info = experiment_lib.task_info(job.target)
  agent = jobs.make_agent(job, plain, info)
  built = time.perf_counter()
  steps = updates * plain['ppo']['rollout_length']
  log = loop.train(agent, venv, len(job.seeds),
                   episodes=steps * plain['ppo']['num_envs'],
                   max_env_steps=steps)
  return built - start, time.perf_counter() - built, int(
      np.sum(log.env_steps))


def measure(tier, methods, updates, rounds, report=print, runs=None):
  """{method: {'seconds_per_1k_steps', 'ratio', 'build_seconds'}} on
  `tier`'s cost target; `ppo` is measured whatever `methods` holds.
  `runs`: runs batched per slice (default the tier's, 20: a cell's)."""
  methods = ['ppo'] + [m for m in methods if m != 'ppo']
  config = tier_config.get_config(tier)
  config.targets = TARGETS[tier]
  config.methods = ','.join(methods)
  if runs:
    config.num_seeds = runs
  experiment = experiment_lib.build(config)
  plain = workdir_lib.plain(config)
  names = [m.name for m in experiment.methods]
  others = names[1:]
  times = {m: [] for m in names}
  ratios = {m: [] for m in others}
  builds = {m: [] for m in names}
  steps = {}

  def run(name, k):
    job = experiment.job(TARGETS[tier], name, experiment.seeds)
    build, seconds, n = _slice(job, plain, updates)
    times[name].append(seconds)
    builds[name].append(build)
    steps[name] = n
    report(f'{tier} round {k + 1}/{rounds} {name}: {seconds:.2f} s for '
           f'{n:,} env steps')
    return seconds / n

  for k in range(rounds):
    # Each round in another order, so that no method always runs first
    # (or right after the costliest) in a round; and every slice right
    # after a PPO slice of its own, so that a ratio compares two slices
    # taken a few seconds apart: a machine whose load drifts (other jobs,
    # a test suite) moves both alike.
    order = others[k % len(others):] + others[:k % len(others)]
    for name in order:
      ppo = run('ppo', k)
      ratios[name].append(run(name, k) / ppo)
  per_k = {m: float(np.median(times[m])) / steps[m] * 1000 for m in names}
  out = {'ppo': {'seconds_per_1k_steps': round(per_k['ppo'], 5),
                 'ratio': 1.0,
                 'build_seconds': round(float(np.median(builds['ppo'])), 2)}}
  for m in others:
    out[m] = {'seconds_per_1k_steps': round(per_k[m], 5),
              # The median over rounds of the slice's time per step over its
              # own PPO slice's.
              'ratio': round(float(np.median(ratios[m])), 3),
              'build_seconds': round(float(np.median(builds[m])), 2)}
  return out


def main(argv):
  del argv
  out = {'target': {}, 'updates': FLAGS.updates, 'rounds': FLAGS.rounds,
         'runs': None, 'machine': None, 'command': None, 'tiers': {}}
  from launch.sweep import machine  # pylint: disable=import-outside-toplevel
  out['machine'] = machine.info()
  out['command'] = 'python -m benchmarks.cost ' + ' '.join(
      f'--{k}={v}' for k, v in (('tiers', ','.join(FLAGS.tiers)),
                                ('updates', FLAGS.updates),
                                ('rounds', FLAGS.rounds)))
  for tier in FLAGS.tiers:
    if tier not in TARGETS:
      raise SystemExit(f'error: unknown tier {tier!r}; valid: '
                       f'{", ".join(TARGETS)}.')
    # A method both shipped and named is measured once.
    methods = list(dict.fromkeys(
        (reference_methods(tier) if FLAGS.references else [])
        + list(FLAGS.methods or ())))
    measured = measure(tier, methods, FLAGS.updates, FLAGS.rounds)
    out['target'][tier] = TARGETS[tier]
    out['tiers'][tier] = measured
    out['runs'] = tier_config.get_config(tier).num_seeds
    print(f'\n{tier} tier, {TARGETS[tier]}: cost per 1,000 env steps '
          '(ratio to ppo, same run)')
    for name, m in sorted(measured.items(), key=lambda kv: kv[1]['ratio']):
      print(f'  {name:32s} {m["seconds_per_1k_steps"] * 1000:8.2f} ms  '
            f'{m["ratio"]:6.2f}x')
  if FLAGS.out:
    os.makedirs(os.path.dirname(os.path.abspath(FLAGS.out)), exist_ok=True)
    with atomic.atomic_open(FLAGS.out, 'w') as f:
      json.dump(out, f, indent=1)
    print(f'wrote {FLAGS.out}')


FLAGS = flags.FLAGS
if __name__ == '__main__':
  flags.DEFINE_list('tiers', ['paper', 'ladder'], 'The tiers to measure.')
  flags.DEFINE_list('methods', None, 'Methods to measure beside the '
                    'reference rows (e.g. apgt_a0.5@smp).')
  flags.DEFINE_bool('references', True, 'Measure every method of the '
                    "tier's shipped reference rows (--noreferences: only "
                    'ppo and --methods).')
  flags.DEFINE_integer('updates', 2, 'Updates per slice.')
  flags.DEFINE_integer('rounds', 2, 'Interleaved rounds; the median slice '
                       'counts.')
  flags.DEFINE_string('out', DEFAULT_OUT, 'Where the JSON goes (empty: not '
                      'written).')
  app.run(main)
