"""An experiment config, validated, and the jobs it consists of.

A job trains one method on one target for a block of seeds, all batched in
one process. Seeds are independent, so how runs are split into jobs never
changes a run's numbers.
"""

import dataclasses
import os
from typing import Dict, Tuple

import agents
import baselines
import hetero_suite
from agents import sources as sources_lib
from configs import protocols
from launch import jobs
from launch import methods as methods_lib

# Config keys that change no run's numbers: how runs are executed, and which
# runs exist (a run is keyed by target, method and seed). A workdir may be
# resumed, or extended with more targets, methods or seeds, under other
# values of these; every other key must match. Where the source models lie
# (`sources_dir`) is one of them: what they are is `source_sha256`.
EXECUTION_KEYS = ('num_workers', 'seeds_per_job', 'targets', 'methods',
                  'num_seeds', 'seed_offset', 'export_sources',
                  'export_sources_to', 'command', 'sources_dir')


def _split(text):
  return [p.strip() for p in str(text).split(',') if p.strip()]


def parse_task(task_id: str) -> Tuple[str, str]:
  """`insert4/g` -> ('insert4', 'g'); ValueError for an unknown task."""
  if task_id.count('/') != 1:
    raise ValueError(f'Task id {task_id!r} must be domain/task, e.g. '
                     'insert4/g.')
  domain, task = task_id.split('/')
  kind = hetero_suite.parse_domain(domain)[0]
  if task not in hetero_suite.DOMAINS[kind].SUITE:
    raise ValueError(f'Unknown task {task!r} in {task_id!r}; valid tasks: '
                     f'{", ".join(hetero_suite.DOMAINS[kind].SUITE)}.')
  return domain, task


@dataclasses.dataclass(frozen=True)
class Job:
  """One (target, method, block of seeds)."""

  target: str
  method: str
  seeds: Tuple[int, ...]

  @property
  def key(self) -> str:
    """A file-name-safe id, e.g. `insert4_g__ppo__s0-19`."""
    return (f'{self.target.replace("/", "_")}__{self.method.replace(":", "-")}'
            f'__s{self.seeds[0]}-{self.seeds[-1]}')


@dataclasses.dataclass(frozen=True)
class Experiment:
  """A validated config."""

  config: object
  targets: Tuple[str, ...]
  sources: Tuple[str, ...]
  methods: Tuple[methods_lib.Method, ...]

  @property
  def seeds(self) -> Tuple[int, ...]:
    c = self.config
    return tuple(range(c.seed_offset, c.seed_offset + c.num_seeds))

  def source_path(self, source_id: str) -> str:
    return baselines.source_path(source_id, self.config.sources_dir,
                                 self.config.protocol)

  def source_sha256(self) -> Dict[str, str]:
    """{source id: SHA-256 of its checkpoint}, if any method uses sources."""
    if not any(m.uses_sources for m in self.methods):
      return {}
    return {s: sources_lib.file_sha256(self.source_path(s))
            for s in self.sources}


def task_info(task_id: str) -> agents.TaskInfo:
  """The names and dims of a task, as its agents are told them."""
  env = hetero_suite.load(task_id)
  return agents.TaskInfo(task_id, hetero_suite.state_spec(env).names,
                         hetero_suite.action_spec(env).names)


def check_agents(experiment: Experiment, plain_config) -> None:
  """Builds every (target, method) agent once, with one run, and drops it.

  This checks every value an agent reads (PPO's, `apgt`'s, `ptf`'s and a
  plug-in's own `agent` section, and the sources' fit to each target)
  before a sweep writes anything, so bad input costs one line and leaves
  nothing behind.

  Raises:
    ValueError: naming the method, the target and what is wrong.
  """
  seeds = experiment.seeds[:1]
  for target in experiment.targets:
    info = task_info(target)
    for method in experiment.methods:
      try:
        jobs.make_agent(method.name, seeds, plain_config, info)
      except ValueError as err:
        raise ValueError(f'{method.name} on {target}: {err}') from None
      except TypeError as err:  # A factory that does not fit the contract.
        raise ValueError(f'{method.name} on {target}: the agent factory does '
                         f'not fit agents/core.py\'s contract: {err}') from None


def build(config) -> Experiment:
  """Validates `config`.

  Raises:
    ValueError: one line naming the offending value and the valid choices.
  """
  c = config
  protocols.check(c)
  for key in ('num_seeds', 'episodes', 'num_workers'):
    value = c[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
      raise ValueError(f'{key} must be an integer >= 1, got {value!r}.')
  if c.seeds_per_job < 0:
    raise ValueError(f'seeds_per_job must be >= 0, got {c.seeds_per_job}.')
  if c.time_limit <= 0:
    raise ValueError(f'time_limit must be positive, got {c.time_limit}.')
  targets = tuple(_split(c.targets))
  if not targets:
    raise ValueError('targets is empty; give e.g. insert4/g,insert4/g_prime.')
  for task_id in targets:
    parse_task(task_id)
  sources = tuple(_split(c.sources))
  for task_id in sources:
    parse_task(task_id)
  methods = tuple(methods_lib.parse(m) for m in _split(c.methods))
  if not methods:
    raise ValueError(f'methods is empty; valid: '
                     f'{", ".join(methods_lib.PAPER_METHODS)}.')
  experiment = Experiment(c, targets, sources, methods)
  if any(m.uses_sources for m in methods):
    if not sources:
      raise ValueError('Transfer methods need sources; sources is empty.')
    for source_id in sources:
      path = experiment.source_path(source_id)
      if not os.path.exists(path):
        raise ValueError(f'No source model for {source_id}: {path} does not '
                         'exist (train it with configs/sources.py).')
  return experiment
