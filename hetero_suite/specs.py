"""Named state and action layouts, and the correspondence between tasks.

Every flattened dim of a task's observation gets a name that means the same
physical quantity in every task (`joint_cos/0` is the cosine of the base
joint's angle in every arm). `correspondence` uses the names to reconstruct a
target state in a source task's layout: the paper's state-vector
reconstruction (Sec. III-B, Fig. 3), which keeps the dims that share a
physical meaning and drops the target's extra joints.
"""

import dataclasses
from typing import Mapping, Optional, Tuple

import numpy as np

from hetero_suite import arm


@dataclasses.dataclass(frozen=True)
class StateSpec:
  """The layout of a flat vector: one name per dim, in order.

  Attributes:
    names: one name per flattened dim, `key/index` (e.g. `joint_sin/2`).
    keys: the observation keys in flattening order, each with its size.
  """

  names: Tuple[str, ...]
  keys: Tuple[Tuple[str, int], ...] = ()

  def __post_init__(self):
    object.__setattr__(self, 'names', tuple(self.names))
    object.__setattr__(self, 'keys', tuple(tuple(k) for k in self.keys))
    duplicates = sorted({n for n in self.names if self.names.count(n) > 1})
    if duplicates:
      raise ValueError(f'StateSpec names must be unique; repeated: '
                       f'{duplicates}.')

  @property
  def size(self) -> int:
    return len(self.names)

  def flatten(self, observation) -> np.ndarray:
    """Concatenates an observation dict (leading batch dims allowed).

    Raises:
      ValueError: if a key is missing or has the wrong size.
    """
    if not isinstance(observation, Mapping):
      arr = np.asarray(observation)
      if arr.shape[-1:] != (self.size,):
        raise ValueError(f'Expected a vector of {self.size} dims, got shape '
                         f'{arr.shape}.')
      return arr
    parts = []
    for key, size in self.keys:
      if key not in observation:
        raise ValueError(f'Observation lacks key {key!r}; it has '
                         f'{sorted(observation)}.')
      value = np.asarray(observation[key], dtype=np.float64)
      if value.ndim == 0:
        value = value[None]
      if value.shape[-1] != size:
        raise ValueError(f'Observation key {key!r} has {value.shape[-1]} '
                         f'dims, expected {size}.')
      parts.append(value)
    return np.concatenate(parts, axis=-1)

  @classmethod
  def from_array_specs(cls, specs, axis_names=None) -> 'StateSpec':
    """Builds the spec of an OrderedDict of dm_env array specs.

    Args:
      specs: OrderedDict of `dm_env.specs.Array`, in flattening order.
      axis_names: optional `{key: ('x', 'y', ...)}` naming the components of
        positional keys; other keys are indexed `key/0`, `key/1`, ...
    """
    axis_names = axis_names or {}
    names, keys = [], []
    for key, spec in specs.items():
      size = int(np.prod(spec.shape)) if spec.shape else 1
      keys.append((key, size))
      parts = axis_names.get(key, range(size))
      if len(parts) != size:
        raise ValueError(f'Key {key!r} has {size} dims but axis names '
                         f'{tuple(parts)}.')
      names.extend(f'{key}/{p}' for p in parts)
    return cls(tuple(names), tuple(keys))


def state_spec(env) -> StateSpec:
  """The named state layout of a `hetero_suite` environment."""
  return StateSpec.from_array_specs(env.observation_spec(), arm.AXIS_NAMES)


def action_spec(env) -> StateSpec:
  """The named action layout: `motor/i` drives joint i (0 is the base)."""
  size = env.action_spec().shape[0]
  return StateSpec(tuple(f'motor/{i}' for i in range(size)),
                   (('motor', size),))


def correspondence(source_spec: StateSpec, target_spec: StateSpec,
                   mapping: Optional[Mapping[str, str]] = None) -> np.ndarray:
  """Indices that rebuild a target vector in the source's layout.

  `target_vector[..., idx]` is the source-layout vector: for every k,
  `target_spec.names[idx[k]]` is the dim that corresponds to
  `source_spec.names[k]` (the same name, unless `mapping` says otherwise).
  Target dims that no source dim names, such as the extra joints of a longer
  arm, are dropped (Sec. III-B, Fig. 3).

  Args:
    source_spec: the layout the vector must take (the source task's).
    target_spec: the layout of the vector at hand (the target task's).
    mapping: optional `{source_name: target_name}` that overrides the
      same-name rule for the dims it lists.

  Returns:
    An int64 array of `source_spec.size` indices into the target vector.

  Raises:
    ValueError: if a source dim has no counterpart in the target, or
      `mapping` names a dim that does not exist.
  """
  mapping = dict(mapping or {})
  unknown = sorted(set(mapping) - set(source_spec.names))
  if unknown:
    raise ValueError(f'mapping names source dims {unknown} that the source '
                     f'spec lacks; source dims: {list(source_spec.names)}.')
  position = {name: i for i, name in enumerate(target_spec.names)}
  idx, missing = [], []
  for name in source_spec.names:
    target_name = mapping.get(name, name)
    if target_name not in position:
      missing.append(name if target_name == name
                     else f'{name} (mapped to {target_name})')
    else:
      idx.append(position[target_name])
  if missing:
    raise ValueError(f'Source dims {missing} have no counterpart in the '
                     f'target; target dims: {list(target_spec.names)}.')
  return np.asarray(idx, dtype=np.int64)

