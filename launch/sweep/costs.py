"""What each job of a sweep costs before it runs: its prior seconds.

The ETA (`launch.sweep.eta`) starts from them, and scales them by this
machine's speed as jobs are measured. A job's prior is its seconds on the
machine that made the references, from, in order:

- the reference cell of its target, method and protocol
  (`baselines/scores`): the cell's `wall_seconds` per run-episode (the
  median where several cells match) times the job's runs and episodes;
- for a method with no cell there, PPO's cell on the target times the
  method's cost ratio to PPO per env step (`baselines/cost`, the median over
  its tiers);
- failing both (a plug-in, or an arm no reference has), the rough
  `Job.estimated_cost` (runs, links, wall contacts, agent and network) at
  the reference cells' median seconds per unit of it.
"""

import functools
import glob
import json
import os
import statistics

_BASELINES = os.path.join(os.path.dirname(__file__), '..', '..', 'baselines')


@functools.cache
def _reference_cells():
  """{(target, method, protocol): [seconds per run-episode]} and the same
  of control steps, over the reference cells, and {tier: {method: cost
  ratio to PPO}}."""
  cells, steps = {}, {}
  for path in sorted(glob.glob(os.path.join(_BASELINES, 'scores', '**',
                                            '*.json'), recursive=True)):
    with open(path) as f:
      results = json.load(f).get('results', [])
    for c in results:
      runs = c.get('num_seeds', 0) * c.get('episodes', 0)
      if runs and c.get('wall_seconds'):
        key = (c['target'], c['method'], c.get('protocol'))
        cells.setdefault(key, []).append(c['wall_seconds'] / runs)
      if runs and c.get('env_steps'):
        # Only a cell of the same budget and time limit knows a job's steps
        # (the episodes that end at the goal shorten as it learns).
        key = (c['target'], c['method'], c.get('protocol'), c['episodes'],
               c.get('time_limit'))
        steps.setdefault(key, []).append(c['env_steps'] / runs)
  ratios = {}
  path = os.path.join(_BASELINES, 'cost', 'cost.json')
  if os.path.exists(path):
    with open(path) as f:
      for tier, rows in json.load(f).get('tiers', {}).items():
        ratios[tier] = {m: r['ratio'] for m, r in rows.items()
                        if r.get('ratio')}
  return cells, ratios, steps


def _cell(target, method, protocol, of=0, *budget):
  """The median of the cells' seconds (of=0) or steps (of=2, keyed by the
  `budget`, episodes and time limit, too) per run-episode; None without a
  cell."""
  found = _reference_cells()[of].get((target, method, protocol) + budget)
  return statistics.median(found) if found else None


def _ratio(method):
  """The method's cost ratio to MLP PPO (median over the cost tiers)."""
  ratios = _reference_cells()[1]
  found = [r[method] for r in ratios.values() if method in r]
  return statistics.median(found) if found else None


@functools.cache
def _seconds_per_rough_unit():
  """The reference cells' median seconds per run-episode per unit of
  `Job.estimated_cost`."""
  from launch.sweep import experiment  # pylint: disable=import-outside-toplevel
  cells = _reference_cells()[0]
  return statistics.median(
      statistics.median(s) / experiment.Job(t, m, (0,)).estimated_cost
      for (t, m, _), s in cells.items())


def _rough(target, method):
  """Seconds per run-episode from `Job.estimated_cost`; None where it
  cannot be computed (a method or target the sweep would refuse)."""
  from launch.sweep import experiment  # pylint: disable=import-outside-toplevel
  try:
    return (experiment.Job(target, method, (0,)).estimated_cost
            * _seconds_per_rough_unit())
  except (ValueError, KeyError, statistics.StatisticsError):
    return None


def prior_seconds(job, episodes, protocol):
  """`job`'s seconds on the references' machine, or None where nothing is
  known of it (see the module docstring for the order of the sources).

  Args:
    job: a `launch.sweep.experiment.Job` (its target, method and seeds).
    episodes: learning episodes per run.
    protocol: the sweep's protocol, e.g. 'paper'.
  """
  target, method = getattr(job, 'target', None), getattr(job, 'method', None)
  if target is None or method is None:
    return None
  per_run_episode = _cell(target, method, protocol)
  if per_run_episode is None:
    ppo, ratio = _cell(target, 'ppo', protocol), _ratio(method)
    if ppo is not None and ratio is not None:
      per_run_episode = ppo * ratio
    else:
      per_run_episode = _rough(target, method)
  if per_run_episode is None:
    return None
  return per_run_episode * len(job.seeds) * episodes


def prior_steps(job, episodes, protocol, time_limit):
  """`job`'s control steps, from its reference cell of the same episodes
  and time limit (the episodes that end at the goal shorten as it learns:
  a job's steps are known only from a run of it like it); None without
  one."""
  per_run_episode = _cell(getattr(job, 'target', None),
                          getattr(job, 'method', None), protocol, 2,
                          episodes, time_limit)
  if per_run_episode is None:
    return None
  return per_run_episode * len(job.seeds) * episodes


def priors(jobs, episodes, protocol):
  """{job key: `prior_seconds`} of `jobs`."""
  return {job.key: prior_seconds(job, episodes, protocol) for job in jobs}


def steps(jobs, episodes, protocol, time_limit):
  """{job key: `prior_steps`} of `jobs`."""
  return {job.key: prior_steps(job, episodes, protocol, time_limit)
          for job in jobs}
