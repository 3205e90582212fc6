"""An experiment config, validated, and the jobs it consists of.

A job trains one method on one target for a block of seeds, all batched in
one process. Seeds are independent, so how runs are split into jobs never
changes a run's numbers.
"""

import dataclasses
import inspect
import os
from typing import Dict, Tuple

import agents
import baselines
import hetero_suite
from agents import architectures
from agents import contract
from agents import sources as sources_lib
from configs import protocols
from hetero_suite import checks
from launch.sweep import jobs
from launch.sweep import methods as methods_lib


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


# Relative cost per env step of the paper's agents, from the reference
# sweeps' job times: PTF's option learning and source policies make it about
# 1.7x PPO; APGT's source critics about 1.1x.
_AGENT_COST = {'ptf': 1.7, 'apgt': 1.1}
# And of the modular networks against the MLP, from the same job times:
# about 7x for SMP and 12x for the transformer on the paper tier.
_NETWORK_COST = {'smp': 7.0, 'transformer': 12.0}


@dataclasses.dataclass(frozen=True)
class Job:
  """One (target, method, block of seeds), and the sources it is handed.

  Attributes:
    target: the target task id, e.g. `insert4/g`.
    method: the config's method name, e.g. `apgt_a0.5`.
    seeds: the runs' seeds, batched in one process.
    sources: the experiment's (source id, model path) pairs; a method whose
      agent takes sources gets them, and the record names them.
  """

  target: str
  method: str
  seeds: Tuple[int, ...]
  sources: Tuple[Tuple[str, str], ...] = ()

  @property
  def estimated_cost(self) -> float:
    """A rough relative cost, to start the longest jobs first.

    Runs x links (the physics and the episodes' lengths grow with the arm),
    more for the insert's wall contacts and for the costlier agents. Only
    the order of the jobs depends on it, never a result.
    """
    domain, n_links = hetero_suite.parse_domain(self.target.split('/')[0])
    method = methods_lib.parse(self.method)
    return (len(self.seeds) * (1 + 0.25 * n_links)
            * (1.5 if domain == 'insert' else 1.0)
            * _AGENT_COST.get(method.agent, 1.0)
            * _NETWORK_COST.get(method.network, 1.0))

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
    """Where the model of `source_id` lies (`config.sources_dir`, or the
    shipped models of the config's protocol)."""
    return baselines.source_path(source_id, self.config.sources_dir,
                                 self.config.protocol)

  def job(self, target: str, method: str, seeds: Tuple[int, ...]) -> Job:
    """The job of `seeds` of `method` on `target`, with its sources."""
    return Job(target, method, tuple(seeds),
               tuple((s, self.source_path(s)) for s in self.sources))

  def pending_jobs(self, done) -> Tuple[Job, ...]:
    """The jobs that train every run not in `done`: the reference (PPO on
    each network of the sweep) first, then the rest longest first.

    With `seeds_per_job` 0, a (target, method) pair's pending seeds are
    one job, however few the pairs: runs batched together agree with runs
    trained alone only up to float32 rounding, which training amplifies,
    so a cell rerun by hand (one target, one method) batches its runs as
    the sweep that made the reference did and matches it bit for bit on
    the same machine. A sweep of fewer pairs than workers leaves workers
    idle; `--config.seeds_per_job` splits the pairs. Longest first (LPT scheduling): a long job started last would leave the
    other workers idle at the end of the sweep. PPO first: every verdict
    needs it, and the sweep's partial reports give them as soon as it has
    ended on a target (`launch.sweep.driver`), long before the sweep does.

    Args:
      done: {(target, method, seed)} of the runs already recorded.
    """
    c = self.config
    pairs = [(t, m.name) for t in self.targets for m in self.methods]
    per_job = c.seeds_per_job or c.num_seeds
    out = []
    for target, method in pairs:
      seeds = [s for s in self.seeds if (target, method, s) not in done]
      out.extend(self.job(target, method, seeds[i:i + per_job])
                 for i in range(0, len(seeds), per_job))
    def reference(job):
      return methods_lib.parse(job.method).agent == 'ppo'
    return tuple(sorted(out, key=lambda j: (not reference(j),
                                            -j.estimated_cost)))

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


def _network_fault(err, network):
  """Whether `err` was raised inside the plug-in network `network`'s own
  `network` or `normalizer` (while PPO built it): such a fault is the
  architecture's, not the agent factory's, and is named as the contract's."""
  if ':' not in network:
    return False  # A shipped architecture: its faults are bugs, not input.
  try:
    arch = architectures.resolve(network)
  except ValueError:
    return False
  codes = set()
  for part in ('network', 'normalizer'):
    code = getattr(inspect.unwrap(getattr(type(arch), part, None) or
                                  getattr(arch, part)), '__code__', None)
    if code is not None:
      codes.add(code)
  tb = err.__traceback__
  while tb is not None:
    if tb.tb_frame.f_code in codes:
      return True
    tb = tb.tb_next
  return False


def _check_networks(agent, method, target, info, num_runs) -> None:
  """Runs the actor and critic of an agent built on PPO's networks once
  (`agents.contract.check_networks`); an agent with other internals (no
  `actor`, `critic` and `architecture`) is left alone."""
  if not all(hasattr(agent, k) for k in ('actor', 'critic', 'architecture')):
    return
  cfg = getattr(agent, 'config', None)
  # PPO's actor gives the mean, and with the tanh-softplus head the std's
  # input as well (`PPO.distribution`).
  heads = 2 if getattr(cfg, 'policy_head', 'gaussian') == 'tanh_softplus' else 1
  normalizer = (getattr(agent, 'obs_norm', None)
                if getattr(cfg, 'norm_obs', True) else None)
  try:
    contract.check_networks(method.network, info, agent.actor,
                                 agent.critic, heads * info.act_dim, num_runs,
                                 normalizer)
  except ValueError as err:
    raise ValueError(f'{method.name} on {target}: {err}') from None


def check_agents(experiment: Experiment, plain_config) -> list:
  """Builds every (target, method) agent once, runs its networks, drops it.

  This checks every value an agent reads (PPO's, `apgt`'s, `ptf`'s and a
  plug-in's own `agent` section, and the sources' fit to each target), and
  a plugged-in network's fit to the architecture contract on each target
  (its actor's and critic's output shapes, `forward_runs`), before a sweep
  writes anything, so bad input costs one line and leaves nothing behind.
  Each agent is built with two runs (one if the sweep has one), so that
  `forward_runs` is checked on a proper subset of them.

  Returns:
    The methods whose agents cannot be checkpointed mid-job (no
    `train_state`, `agents.core.resumable`): their jobs restart on resume.

  Raises:
    ValueError: naming the method, the target and what is wrong.
  """
  restarting = set()
  for target in experiment.targets:
    info = task_info(target)
    for method in experiment.methods:
      job = experiment.job(target, method.name, experiment.seeds[:2])
      try:
        agent = jobs.make_agent(job, plain_config, info)
      except ValueError as err:
        raise ValueError(f'{method.name} on {target}: {err}') from None
      except Exception as err:  # pylint: disable=broad-except
        if _network_fault(err, method.network):
          raise ValueError(
              f'{method.name} on {target}: the network {method.network} '
              'breaks the architecture contract (agents/architectures.py): '
              f'building it raised {type(err).__name__}: '
              f'{" ".join(str(err).split())}') from None
        if isinstance(err, TypeError):  # A factory that does not fit.
          raise ValueError(f'{method.name} on {target}: the agent factory '
                           'does not fit agents/core.py\'s contract: '
                           f'{err}') from None
        raise
      _check_networks(agent, method, target, info, len(job.seeds))
      if not agents.core.resumable(agent):
        restarting.add(method.name)
  return sorted(restarting)


def build(config) -> Experiment:
  """Validates `config`.

  Raises:
    ValueError: one line naming the offending value and the valid choices.
  """
  c = config
  protocols.check(c)
  for key in ('num_seeds', 'episodes', 'num_workers'):
    checks.check_integer(key, c[key])
  checks.check_integer('seeds_per_job', c.seeds_per_job, minimum=0)
  if c.time_limit <= 0:
    raise ValueError(f'time_limit must be positive, got {c.time_limit}.')
  every = c.get('checkpoint_seconds', 60.0)
  if (isinstance(every, bool) or not isinstance(every, (int, float))
      or not 0 <= every < float('inf')):
    raise ValueError('checkpoint_seconds must be a number of seconds >= 0 '
                     f'(0: no mid-job checkpoints), got {every!r}.')
  checks.check_integer('ray_max_retries', c.get('ray_max_retries', 3),
                       minimum=0)
  checks.check_integer('evaluation_episodes', c.get('evaluation_episodes', 0),
                       minimum=0)
  if not isinstance(c.get('watch', False), bool):
    raise ValueError(f"watch must be True or False, got {c.get('watch')!r}.")
  if not isinstance(c.get('checkpoint_dir', ''), str):
    raise ValueError('checkpoint_dir must be a directory or a URI (file://, '
                     f"s3://, gs://), or '' for <workdir>/resume; got "
                     f"{c.get('checkpoint_dir')!r}.")
  targets = tuple(_split(c.targets))
  if not targets:
    raise ValueError('targets is empty; give e.g. insert4/g,insert4/g_prime.')
  for task_id in targets:
    parse_task(task_id)
  sources = tuple(_split(c.sources))
  for task_id in sources:
    parse_task(task_id)
  # Each name carries its network: the sweep's ppo.architecture for a
  # method that names none (`apgt_a0.5` on smp is `apgt_a0.5@smp`).
  architectures.check_name(c.ppo.architecture)
  methods = tuple(methods_lib.parse(m, c.ppo.architecture)
                  for m in _split(c.methods))
  seen = {}
  for given, method in zip(_split(c.methods), methods, strict=True):
    if method.name in seen:
      raise ValueError(f'methods names {method.name} twice ({seen[method.name]}'
                       f' and {given}); give each method once.')
    seen[method.name] = given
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
