"""Mid-job checkpoints: live training objects as tensors and plain data.

A job that is stopped mid-way resumes bit for bit from three trees: the
agent's (`Agent.train_state()`), the environments' (`VectorEnv.get_state()`)
and the loop's (`agents.loop.train`'s `on_checkpoint`). Each is written
with `torch.save` and read back with `torch.load(weights_only=True)`, which
unpickles tensors and plain Python data (dict, list, tuple, str, int, float,
bool, None) and nothing else: no numpy array, no numpy scalar, no code.

- `encode(tree)` / `decode(tree)`: numpy arrays and scalars become marked
  tensors and come back with their dtype (bool and unsigned ones too);
  tensors are copied; Python ints of any size pass as they are (128-bit
  PCG64 states included: `weights_only` loads them).
- `capture(obj, names)` / `apply(obj, names, state)`: the attributes `names`
  of a live object (dotted paths reach into its parts, `archive.states`).
  `apply` restores modules, parameters and tensors, optimisers, generators
  and any object with `state_dict`/`load_state_dict` in place, so that an
  optimiser's references to its parameters stay valid; it replaces plain
  values (arrays, counters, dicts of arrays).
- `agent_state(agent, names)` / `load_agent_state(agent, names, state)`:
  `capture` and `apply` with the agent's class, task and seeds, checked on
  loading (what `PPO.train_state` and `PPO.load_train_state` call).
"""

import collections
from typing import Any, Dict, Sequence

import numpy as np
import torch

AGENT_FORMAT = 'hetero-suite-agent-state/1'

# The marker of an encoded numpy array or scalar (a dict key no state of
# this project uses; `encode` refuses a dict that has it).
_NUMPY = '__numpy__'
# The dtypes a tensor holds exactly (torch has each of them).
_KINDS = 'biufc'


def _where(where, key):
  return f'{where}[{key!r}]'


def encode(tree: Any, where: str = 'state') -> Any:
  """A copy of `tree` that `torch.load(weights_only=True)` reads back.

  Args:
    tree: tensors, numpy arrays and scalars, and plain Python data (dict
      with str or int keys, list, tuple, str, int, float, bool, None),
      nested.
    where: what `tree` is, for the error message.

  Returns:
    The same structure with every numpy array or scalar replaced by a
    marked tensor (`decode` restores it) and every tensor copied.

  Raises:
    ValueError: naming the place in `tree` of anything else (an object,
      a numpy array of strings or objects, a list subclass).
  """
  if isinstance(tree, np.generic) or isinstance(tree, np.ndarray):
    # Before the Python types: np.float64 is a float subclass.
    array = np.asarray(tree)
    if array.dtype.kind not in _KINDS:
      raise ValueError(f'{where}: cannot encode a numpy array of dtype '
                       f'{array.dtype} (numbers and bools only).')
    native = array.astype(array.dtype.newbyteorder('='), order='C',
                          copy=True)
    return {_NUMPY: torch.from_numpy(native),
            'dtype': array.dtype.str, 'scalar': isinstance(tree, np.generic)}
  if isinstance(tree, torch.Tensor):
    return tree.detach().clone()
  if tree is None or type(tree) in (bool, int, float, str):
    return tree
  if type(tree) in (list, tuple):
    return type(tree)(encode(v, _where(where, i)) for i, v in enumerate(tree))
  if type(tree) in (dict, collections.OrderedDict):
    if _NUMPY in tree:
      raise ValueError(f'{where}: a dict with the reserved key {_NUMPY!r}.')
    out = type(tree)()
    for key, value in tree.items():
      if type(key) not in (str, int, bool):
        raise ValueError(f'{where}: cannot encode the dict key {key!r} '
                         '(str or int keys only).')
      out[key] = encode(value, _where(where, key))
    return out
  raise ValueError(f'{where}: cannot encode a {type(tree).__name__} (tensors, '
                   'numpy arrays and plain data only).')


def decode(tree: Any) -> Any:
  """`encode`'s inverse: marked tensors back to numpy (their dtype), every
  tensor copied; a tree with numpy arrays in it passes as it is."""
  if isinstance(tree, dict):
    if _NUMPY in tree:
      array = tree[_NUMPY].numpy().astype(np.dtype(tree['dtype']), copy=True)
      return array[()] if tree.get('scalar') else array
    return type(tree)((k, decode(v)) for k, v in tree.items())
  if isinstance(tree, (list, tuple)):
    return type(tree)(decode(v) for v in tree)
  if isinstance(tree, torch.Tensor):
    return tree.clone()
  if isinstance(tree, np.ndarray):
    return tree.copy()
  return tree


def _stateful(value) -> bool:
  """Whether `value` is restored in place rather than replaced."""
  return isinstance(value, (torch.nn.Module, torch.Tensor, torch.Generator,
                            np.random.Generator, np.random.RandomState)) or (
      callable(getattr(value, 'state_dict', None))
      and callable(getattr(value, 'load_state_dict', None)))


def _holds_stateful(value) -> bool:
  if isinstance(value, (list, tuple)):
    return any(_stateful(v) or _holds_stateful(v) for v in value)
  if isinstance(value, dict):
    return any(_stateful(v) or _holds_stateful(v) for v in value.values())
  return False


def _capture(value, where):
  if isinstance(value, torch.nn.Module):
    return encode(dict(value.state_dict()), where)
  if isinstance(value, torch.Tensor):
    return value.detach().clone()
  if isinstance(value, torch.Generator):
    return value.get_state().clone()
  if isinstance(value, np.random.Generator):
    return encode(value.bit_generator.state, where)
  if isinstance(value, np.random.RandomState):
    return encode(value.get_state(legacy=False), where)
  if _stateful(value):  # Optimisers (RunAdam too), normalisers, archives.
    return encode(value.state_dict(), where)
  if isinstance(value, (list, tuple)) and _holds_stateful(value):
    return type(value)(_capture(v, _where(where, i))
                       for i, v in enumerate(value))
  if isinstance(value, dict) and _holds_stateful(value):
    return {k: _capture(v, _where(where, k)) for k, v in value.items()}
  return encode(value, where)


def _restore(current, state, where):
  """`state` restored into `current` in place where it is stateful (then
  `current` is returned), else the plain value to set."""
  if isinstance(current, (list, tuple)) and _holds_stateful(current):
    if not isinstance(state, (list, tuple)) or len(state) != len(current):
      raise ValueError(f'{where} does not fit: {len(current)} entries '
                       'wanted.')
    values = [_restore(c, s, _where(where, i))
              for i, (c, s) in enumerate(zip(current, state, strict=True))]
    if isinstance(current, tuple):
      return type(current)(values)
    current[:] = values
    return current
  if isinstance(current, dict) and _holds_stateful(current):
    if not isinstance(state, dict) or set(state) != set(current):
      raise ValueError(f'{where} does not fit: keys {sorted(current)} '
                       'wanted.')
    for key in current:
      current[key] = _restore(current[key], state[key], _where(where, key))
    return current
  try:
    if isinstance(current, torch.nn.Module):
      current.load_state_dict(state)
    elif isinstance(current, torch.Tensor):
      if tuple(current.shape) != tuple(state.shape):
        raise ValueError(f'shape {tuple(state.shape)}, this one has '
                         f'{tuple(current.shape)}')
      with torch.no_grad():
        current.copy_(state)
    elif isinstance(current, torch.Generator):
      current.set_state(state)
    elif isinstance(current, np.random.Generator):
      current.bit_generator.state = decode(state)
    elif isinstance(current, np.random.RandomState):
      current.set_state(decode(state))
    elif _stateful(current):
      current.load_state_dict(decode(state))
    else:
      return decode(state)
  except (RuntimeError, KeyError, TypeError, ValueError,
          AttributeError) as err:
    # One line naming the attribute, not a traceback from deep inside
    # load_state_dict.
    text = ' '.join(str(err).split())
    raise ValueError(f'{where} does not fit: {type(err).__name__}: '
                     f'{text}') from None
  return current


def _parent(obj, name):
  """The object that holds the attribute `name` (dotted) and its last
  part."""
  *path, attr = name.split('.')
  for part in path:
    obj = getattr(obj, part)
  return obj, attr


def capture(obj: Any, names: Sequence[str]) -> Dict[str, Any]:
  """The attributes `names` of `obj` as a tree `weights_only` reads back.

  Modules give their `state_dict`, tensors a copy, torch generators
  `get_state()`, numpy generators their bit generator's state, a
  RandomState `get_state(legacy=False)`, any other object with `state_dict`
  and `load_state_dict` (an optimiser) its `state_dict`; lists and dicts of
  these per entry; anything else is encoded as data (`encode`).

  Args:
    obj: the live object (an agent).
    names: attribute names; a dotted name reaches into a part.

  Returns:
    {name: encoded state}.

  Raises:
    ValueError: naming an attribute `obj` lacks or a value that cannot be
      encoded.
  """
  out = {}
  label = type(obj).__name__
  for name in names:
    try:
      parent, attr = _parent(obj, name)
      value = getattr(parent, attr)
    except AttributeError:
      raise ValueError(f'{label} has no attribute {name!r} to save.') from None
    out[name] = _capture(value, f'{label}.{name}')
  return out


def apply(obj: Any, names: Sequence[str], state: Dict[str, Any]) -> None:
  """Restores `capture(obj, names)`'s tree into `obj`.

  Stateful attributes (modules, parameters and other tensors, optimisers,
  generators, objects with `load_state_dict`; lists and dicts of them) are
  restored in place, so references to them (an optimiser's parameters)
  stay valid; every other attribute is set to a copy of the saved value.

  Raises:
    ValueError: naming what is missing or extra in `state`, or the
      attribute whose saved state does not fit.
  """
  label = type(obj).__name__
  missing = [n for n in names if n not in state]
  extra = sorted(set(state) - set(names))
  if missing or extra:
    raise ValueError(f'{label} state does not fit: missing {missing}, '
                     f'unexpected {extra}.')
  for name in names:
    try:
      parent, attr = _parent(obj, name)
      current = getattr(parent, attr)
    except AttributeError:
      raise ValueError(f'{label} has no attribute {name!r} to restore.'
                       ) from None
    value = _restore(current, state[name], f'{label}.{name}')
    if value is not current:
      setattr(parent, attr, value)


def agent_state(agent, names: Sequence[str]) -> Dict[str, Any]:
  """`capture(agent, names)` with what it belongs to: the agent's class,
  task and seeds."""
  return {'format': AGENT_FORMAT, 'agent': type(agent).__name__,
          'task_id': agent.task.task_id, 'seeds': list(agent.seeds),
          'attributes': capture(agent, names)}


def load_agent_state(agent, names: Sequence[str], state) -> None:
  """Restores `agent_state`'s tree into `agent`, built by the same factory
  with the same seeds.

  Raises:
    ValueError: one line, for a tree of another format, agent class, task
      or seeds (naming each difference), or one that does not fit.
  """
  if not isinstance(state, dict) or state.get('format') != AGENT_FORMAT:
    raise ValueError(f'Not an agent training state (format {AGENT_FORMAT}).')
  mine = {'agent': type(agent).__name__, 'task_id': agent.task.task_id,
          'seeds': list(agent.seeds)}
  diff = [f'{k} {state.get(k)!r} (this agent: {v!r})'
          for k, v in mine.items() if state.get(k) != v]
  if diff:
    raise ValueError(f'The training state is of another agent: '
                     f'{", ".join(diff)}.')
  apply(agent, names, state['attributes'])
