"""The agent interface the training loop depends on, and the agent registry.

As acme's `core.py`, a few small abstract methods with documented contracts.
Every agent here trains R independent runs (seeds) at once: arrays carry a
leading seed axis R and an environment axis B, `[R, B, ...]`. The loop
(`agents.loop.train`) calls, per control step:

    actions = agent.act(obs)                       # [R, B, act_dim]
    ... step the environments ...
    agent.observe(Transition(...))
    metrics = agent.update()                       # None until ready

Any class that implements this interface plugs into the loop and the
launcher; register it by name with `register`, or name it by import path
(`my_pkg.my_module:MyAgent`) where a method name is expected.
"""

import abc
import dataclasses
import difflib
import importlib
import inspect
from typing import Any, Callable, Dict, Mapping, Optional

import numpy as np


@dataclasses.dataclass(frozen=True)
class Transition:
  """One control step of every env of every run.

  Attributes:
    obs: observations the actions were chosen on, [R, B, obs_dim].
    actions: the actions taken, [R, B, act_dim].
    reward: [R, B].
    terminated: [R, B] bool; the episode ended in a true terminal state
      (no bootstrap).
    truncated: [R, B] bool; the time limit ended the episode (bootstrap
      from `final_obs`).
    next_obs: [R, B, obs_dim]; after an auto-reset, the new episode's first
      observation.
    final_obs: [R, B, obs_dim]; the ended episode's last observation where
      `terminated | truncated`, NaN elsewhere.
  """

  obs: np.ndarray
  actions: np.ndarray
  reward: np.ndarray
  terminated: np.ndarray
  truncated: np.ndarray
  next_obs: np.ndarray
  final_obs: np.ndarray


@dataclasses.dataclass(frozen=True)
class TaskInfo:
  """What an agent is told about the task it learns.

  Attributes:
    task_id: `domain/task`, e.g. `insert4/g`.
    state_names: one name per observation dim (`hetero_suite.StateSpec`).
    action_names: one name per action dim.
  """

  task_id: str
  state_names: tuple
  action_names: tuple

  @property
  def obs_dim(self) -> int:
    return len(self.state_names)

  @property
  def act_dim(self) -> int:
    return len(self.action_names)


class Agent(abc.ABC):
  """R independent learners behind one batched interface.

  Resuming mid-job (optional, so not declared here: `resumable(agent)`
  tells whether an agent has it). An agent that can be stopped mid-way and
  resumed bit for bit has the pair

      state = agent.train_state()      # tensors and plain data only
      agent.load_train_state(state)

  `train_state()` returns everything the runs' future depends on (networks,
  optimiser state, normaliser, every RNG, counters, what is stored for the
  next update), as a tree that `torch.save` writes and
  `torch.load(weights_only=True)` reads back (`agents.train_state`). An
  agent built fresh by the same factory with the same task, seeds and
  config, given `load_train_state(state)`, continues exactly as the agent
  that saved it would have. The state is taken at an update boundary, right
  after `update()` returned metrics (`agents.loop.train`'s
  `on_checkpoint`). PPO has the pair, and an agent built on PPO inherits it:
  it lists its own state in `TRAIN_STATE` (`agents.ppo.agent.PPO`).
  """

  num_seeds: int

  @abc.abstractmethod
  def act(self, obs: np.ndarray) -> np.ndarray:
    """Actions for observations [R, B, obs_dim], in the action bounds."""

  @abc.abstractmethod
  def observe(self, transition: Transition) -> None:
    """Records one step of every env of every run."""

  @abc.abstractmethod
  def update(self) -> Optional[Dict[str, np.ndarray]]:
    """Learns if enough has been observed; returns metrics or None.

    Metrics are arrays with a leading seed axis [R], e.g. `losses/policy`.
    """

  def freeze(self, seed_mask: np.ndarray) -> None:
    """Stops learning for the runs where `seed_mask` [R] is True.

    The loop freezes a run once it has its budget of episodes, so that a
    run's model does not depend on how long the other runs in the batch
    take. The default raises: an agent that learns must support it.
    """
    raise NotImplementedError

  @abc.abstractmethod
  def save(self, path: str) -> None:
    """Writes a checkpoint to `path` atomically."""

  @abc.abstractmethod
  def restore(self, path: str) -> None:
    """Loads a checkpoint written by `save`."""


def resumable(agent) -> bool:
  """Whether `agent` can be checkpointed mid-job: it has both
  `train_state()` and `load_train_state(state)` (`Agent`'s docstring)."""
  return all(callable(getattr(agent, name, None))
             for name in ('train_state', 'load_train_state'))


def declared_options(factory: Callable) -> Dict[str, Any]:
  """{key: default} of the options `factory` declares, which may be set
  from the command line (`--config.agent.KEY=VALUE`): those of its
  `default_config()` (a mapping, or a ConfigDict), else the fields of the
  dataclass its `options` parameter is annotated with or defaults to;
  {} for a factory that declares none."""
  make_default = getattr(factory, 'default_config', None)
  if callable(make_default):
    found = make_default()
    return dict(found.to_dict() if hasattr(found, 'to_dict') else found)
  try:
    param = inspect.signature(factory).parameters.get('options')
  except (TypeError, ValueError):
    param = None
  if param is None:
    return {}
  for hint in (param.annotation, param.default):
    if dataclasses.is_dataclass(hint):
      return {f.name: (getattr(hint, f.name) if not isinstance(hint, type)
                       else f.default) for f in dataclasses.fields(hint)
              if f.default is not dataclasses.MISSING
              or not isinstance(hint, type)}
    if isinstance(hint, Mapping):
      return dict(hint)
  return {}


def options_from(cls, options=None, **overrides):
  """A frozen options dataclass from None, an instance or a mapping.

  Raises:
    ValueError: for a key that is not a field, naming the valid ones.
  """
  if options is None:
    values = {}
  elif isinstance(options, cls):
    values = dataclasses.asdict(options)
  elif not (isinstance(options, Mapping) or hasattr(options, 'to_dict')):
    raise ValueError(f'Expected a {cls.__name__} or a mapping, got '
                     f'{options!r}.')
  else:
    values = dict(options.to_dict() if hasattr(options, 'to_dict')
                  else options)
  values.update({k: v for k, v in overrides.items() if v is not None})
  known = {f.name for f in dataclasses.fields(cls)}
  unknown = sorted(set(values) - known)
  if unknown:
    raise ValueError(f'Unknown {cls.__name__} keys {unknown}; valid: '
                     f'{sorted(known)}.')
  return cls(**values)


# The factory contract (what the launcher calls, and `make`):
#
#   factory(task: TaskInfo, seeds: sequence of int, config, **kwargs) -> Agent
#
# - `config`: PPO's config (a dict of `PPOConfig` fields, `config.ppo` of
#   the experiment), which every agent gets; an agent not built on PPO may
#   ignore it.
# - `sources` (only if the factory names a parameter `sources`; **kwargs
#   does not count): one `agents.sources.SourceModel` per entry of the
#   experiment's `config.sources`, in that order, already fitted to `task`
#   (state and action correspondence).
# - `options` (only if the factory names it): the agent's own config
#   section as a dict: `config.agent` for an agent named by import path or a
#   registered plug-in, `config.apgt` / `config.ptf` for the paper's.
# - `pretrained_dir` (only if the factory names it): the directory of the
#   shipped pretrained models (`baselines/modular/`, with `models.json`),
#   where the modular family looks for the experiment's; an agent never
#   reads `baselines` itself.
# - the method name's own keyword arguments (e.g. `alpha` of `apgt_a0.5`).
AgentFactory = Callable[..., Agent]


def check_rollout_loop(agent, name: str) -> None:
  """Refuses an agent built on PPO on its segments loop (the `authors`
  protocol) where it has not been made to run there: its hooks would see
  whole rollouts of every run at once, not each run's own segment (PPO,
  APGT and PTF run there; the four baselines do not yet).

  Raises:
    ValueError: naming the agent and the loop.
  """
  if agent.config.loop != 'rollout':
    raise ValueError(f"{name} runs on PPO's 'rollout' loop only, got loop "
                     f"{agent.config.loop!r} (the authors protocol runs the "
                     "paper's six methods so far).")


def accepts(factory: AgentFactory, name: str) -> bool:
  """Whether `factory` names a parameter `name` in its signature.

  Only a named parameter counts: a `**kwargs` factory (e.g. a subclass that
  forwards everything to `PPO.__init__`) is handed neither `sources` nor
  `options`, which it might pass on to a base that takes neither.
  """
  try:
    params = inspect.signature(factory).parameters
  except (TypeError, ValueError):
    return False
  return name in params and params[name].kind in (
      inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
_REGISTRY: Dict[str, AgentFactory] = {}


def register(name: str, factory: AgentFactory) -> None:
  """Registers an agent factory under a method name (as in configs)."""
  if name in _REGISTRY and _REGISTRY[name] is not factory:
    raise ValueError(f'Agent name {name!r} is already registered.')
  _REGISTRY[name] = factory


def registered_names():
  return tuple(sorted(_REGISTRY))


def resolve(name: str) -> AgentFactory:
  """The factory for a registered name or a `module.path:Attribute`.

  Raises:
    ValueError: for an unknown name or an import path that does not resolve
      to a callable; the message lists the registered names.
  """
  if name in _REGISTRY:
    return _REGISTRY[name]
  if ':' in name:
    module_name, _, attr = name.partition(':')
    try:
      module = importlib.import_module(module_name)
    except ImportError as err:
      raise ValueError(f'Cannot import agent module {module_name!r} from '
                       f'{name!r}: {err}.') from None
    factory = getattr(module, attr, None)
    if not callable(factory):
      # Its module's callables, the nearest first: a case slip
      # (`goalbc:GoalBc`) is the usual cause.
      names = [n for n in dir(module)
               if not n.startswith('_') and callable(getattr(module, n))]
      close = difflib.get_close_matches(attr, names, n=1, cutoff=0.6) or [
          n for n in names if n.lower() == attr.lower()]
      hint = f'; did you mean {module_name}:{close[0]}?' if close else (
          f'; {module_name} has {", ".join(sorted(names)[:8])}' if names
          else '')
      raise ValueError(f'{name!r} does not name a callable agent factory'
                       f'{hint}')
    return factory
  raise ValueError(f'Unknown agent {name!r}; registered agents: '
                   f'{", ".join(registered_names())}, or an import path '
                   "'my_pkg.my_module:MyAgent'.")


def make(name: str, task: TaskInfo, seeds, config: Any = None,
         **kwargs) -> Agent:
  """Builds the agent `name` for `task` with one run per seed."""
  return resolve(name)(task, seeds, config, **kwargs)
