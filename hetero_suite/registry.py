"""The suite's registry: its domains, its task lists and `load`.

Everything `hetero_suite` exports, loaded by the package on first use
(`hetero_suite/__init__.py`), so that its light modules (`atomic`,
`goals`, `checks`) are imported without dm_control and MuJoCo. Use the
names through the package: `hetero_suite.load`, `hetero_suite.ALL_TASKS`.
"""

import collections.abc
import inspect
import re

from hetero_suite import arm
from hetero_suite import goals
from hetero_suite import insert
from hetero_suite import reacher
from hetero_suite import witness
from hetero_suite.specs import action_spec
from hetero_suite.specs import correspondence
from hetero_suite.specs import state_spec
from hetero_suite.specs import StateSpec

# Explicit registry of the domains (rather than a scan of module attributes).
DOMAINS = {'reacher': reacher, 'insert': insert}

_DOMAIN_RE = re.compile(r'^([a-z]+)(\d+)$')


def parse_domain(domain_name: str):
  """Splits `insert4` into `('insert', 4)`.

  Raises:
    ValueError: for a malformed name, an unknown domain or N out of range.
  """
  valid = (f'valid domains: {", ".join(sorted(DOMAINS))} followed by a number '
           f'of links in [{arm.MIN_LINKS}, {arm.MAX_LINKS}], e.g. reacher2, '
           'insert4')
  if not isinstance(domain_name, str):
    raise ValueError(f'Domain name must be a string, got {domain_name!r}; '
                     f'{valid}.')
  match = _DOMAIN_RE.match(domain_name)
  if not match or match.group(1) not in DOMAINS:
    raise ValueError(f'Unknown domain {domain_name!r}; {valid}.')
  n_links = int(match.group(2))
  if (not arm.MIN_LINKS <= n_links <= arm.MAX_LINKS
      or match.group(2) != str(n_links)):
    raise ValueError(f'Domain {domain_name!r} has {match.group(2)} links, '
                     f'out of range; {valid}.')
  return match.group(1), n_links


def _solvable(domain: str, n_links: int, task_name: str) -> bool:
  """Whether the task has a witness (checked in MuJoCo by the tests)."""
  if task_name == goals.RANDOM:
    # Random goals: every distance the domain draws must have a witness.
    lo, hi = (goals.RANDOM_GOAL_DISTANCE if domain == 'reacher'
              else (goals.GOAL_DISTANCE, goals.GOAL_DISTANCE))
    return all(witness.witness_qpos(n_links, (d, 0.0)) is not None
               for d in (lo, hi))
  return witness.witness_qpos(
      n_links, goals.FIXED_GOALS[task_name].xy) is not None


def _all_tasks():
  tasks = []
  for domain in DOMAINS:
    for n_links in range(arm.MIN_LINKS, arm.MAX_LINKS + 1):
      for task_name in goals.TASK_NAMES:
        if _solvable(domain, n_links, task_name):
          tasks.append((f'{domain}{n_links}', task_name))
  return tuple(tasks)


# Every (domain_name, task_name) with a witness, N from 1 to 10.
ALL_TASKS = _all_tasks()

# The tasks of the paper's study (Sec. IV-B and IV-C).
PAPER_TASKS = tuple(
    [(f'reacher{n}', t) for n in (2, 3, 4) for t in goals.FIXED_GOALS]
    + [(f'insert{n}', t) for n in (3, 4) for t in goals.TARGET_GOALS])

TASKS_BY_DOMAIN = {}
for _domain, _task in ALL_TASKS:
  TASKS_BY_DOMAIN.setdefault(_domain, []).append(_task)
TASKS_BY_DOMAIN = {d: tuple(t) for d, t in TASKS_BY_DOMAIN.items()}
del _domain, _task


def _keyword_names(function, exclude=()):
  """Names `function` takes as keyword arguments, less `exclude` and privates."""
  kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD,
           inspect.Parameter.KEYWORD_ONLY)
  return tuple(sorted(
      name for name, param in inspect.signature(function).parameters.items()
      if param.kind in kinds and name not in exclude
      and not name.startswith('_')))


def _check_kwargs(what, kwargs, valid, hints):
  """Raises ValueError for a non-mapping `kwargs` or a key not in `valid`."""
  if kwargs is None:
    return {}
  if not isinstance(kwargs, collections.abc.Mapping):
    raise ValueError(f'{what} must be a dict, got {kwargs!r}; valid keys: '
                     f'{", ".join(valid)}.')
  unknown = [key for key in kwargs if key not in valid]
  if unknown:
    hint = ''.join(f' ({hints[key]})' for key in unknown if key in hints)
    raise ValueError(
        f'Unknown {what} key{"s" if len(unknown) > 1 else ""} '
        f'{", ".join(map(repr, unknown))}{hint}; valid keys: '
        f'{", ".join(valid)}.')
  return dict(kwargs)


def load(domain_name, task_name=None, task_kwargs=None,
         environment_kwargs=None, visualize_reward=False):
  """Returns an environment from a domain name, task name and settings.

  As `dm_control.suite.load`. Any N from 1 to 10 and any goal can be built,
  listed in `ALL_TASKS` or not. `load('insert4/g')` is shorthand for
  `load('insert4', 'g')`.

  Args:
    domain_name: `reacherN` or `insertN`, N in [1, 10]; or `domain/task`,
      e.g. `insert4/g`, with `task_name` left out.
    task_name: a goal name: `G1`, `G2`, `G3`, `G4`, `g`, `g_prime`, `random`;
      None only when `domain_name` is `domain/task`.
    task_kwargs: optional dict for the task factory: `time_limit` (seconds),
      `random` (a seed or `numpy.random.RandomState`), `include_velocity`.
    environment_kwargs: optional dict for the `control.Environment`, e.g.
      `control_timestep`, `flat_observation`, `legacy_step`.
    visualize_reward: whether rendered frames highlight a reached goal.

  Returns:
    A `dm_control.rl.control.Environment`.

  Raises:
    ValueError: for an unknown domain or task, N out of range, a missing task
      name, or an unknown key in `task_kwargs` or `environment_kwargs`; the
      message names the offending value and the valid choices.
  """
  if isinstance(domain_name, str) and '/' in domain_name:
    if task_name is not None:
      raise ValueError(
          f'Domain name {domain_name!r} has a task and task_name '
          f'{task_name!r} is given too; give one, e.g. load({domain_name!r}) '
          f'or load({domain_name.split("/", 1)[0]!r}, {task_name!r}).')
    domain_name, task_name = domain_name.split('/', 1)
  domain, n_links = parse_domain(domain_name)
  suite = DOMAINS[domain].SUITE
  if task_name is None:
    raise ValueError(
        f'No task name for domain {domain_name!r}; give a task name, e.g. '
        f"load({domain_name!r}, 'g') or load('{domain_name}/g'); valid "
        f'tasks: {", ".join(suite)}.')
  if task_name not in suite:
    raise ValueError(f'Unknown task {task_name!r} for domain {domain_name!r}; '
                     f'valid tasks: {", ".join(suite)}.')
  factory = suite[task_name]
  task_kwargs = _check_kwargs(
      'task_kwargs', task_kwargs,
      _keyword_names(factory, exclude=('n_links', 'environment_kwargs')),
      {'n_links': 'the number of links is in the domain name',
       'environment_kwargs': 'a separate argument of load'})
  environment_kwargs = _check_kwargs(
      'environment_kwargs', environment_kwargs,
      _keyword_names(arm.Environment.__init__,
                     exclude=('self', 'physics', 'task', 'time_limit')),
      {'time_limit': 'time_limit goes in task_kwargs'})
  env = factory(n_links, environment_kwargs=environment_kwargs, **task_kwargs)
  env.task.visualize_reward = visualize_reward
  return env


# Imported last: vector.py builds its sub-envs with `load`.
from hetero_suite.vector import VectorEnv  # noqa: E402

__all__ = [
    'ALL_TASKS', 'DOMAINS', 'PAPER_TASKS', 'StateSpec', 'TASKS_BY_DOMAIN',
    'VectorEnv',
    'action_spec', 'correspondence', 'load', 'parse_domain', 'state_spec',
]
