"""Checkpoints: tensors and plain data only, loaded with `weights_only=True`.

A checkpoint holds the networks, the observation normaliser, the task's
state and action names, the config, the seeds and the package versions, so
that a model is never applied to a task it does not fit. Loading uses
`torch.load(weights_only=True)`: no pickled code runs from a file.
"""

from importlib import metadata

import torch

from hetero_suite import atomic

FORMAT = 'hetero-suite-checkpoint/1'


def _versions():
  out = {}
  for name in ('hetero-suite', 'torch', 'mujoco', 'dm-control', 'numpy'):
    try:
      out[name] = metadata.version(name)
    except metadata.PackageNotFoundError:
      out[name] = 'unknown'
  return out


def _take(tree, idx, num_seeds):
  """Keeps runs `idx` of every tensor whose leading axis is the seed axis."""
  if isinstance(tree, dict):
    return {k: _take(v, idx, num_seeds) for k, v in tree.items()}
  if torch.is_tensor(tree) and tree.dim() and tree.shape[0] == num_seeds:
    return tree[idx].clone()
  return tree


def save(path, agent, seed_indices=None):
  """Writes `agent` (with `state_dict`, `task`, `seeds`, `config`) atomically.

  Args:
    path: the file to write; its directory must exist.
    agent: the agent.
    seed_indices: optional run indices to keep (the optimizer state is then
      dropped: the file is for inference or transfer, not resuming).
  """
  state = agent.state_dict()
  seeds = list(agent.seeds)
  if seed_indices is not None:
    idx = torch.as_tensor(list(seed_indices), dtype=torch.long)
    state.pop('optimizer', None)
    state = _take(state, idx, agent.num_seeds)
    seeds = [seeds[i] for i in idx.tolist()]
  payload = {
      'format': FORMAT,
      'agent': type(agent).__name__,
      'task_id': agent.task.task_id,
      'state_names': list(agent.task.state_names),
      'action_names': list(agent.task.action_names),
      'seeds': seeds,
      'config': dict(agent.config.to_dict()),
      'versions': _versions(),
      'state': state,
  }
  with atomic.atomic_open(path, 'wb') as f:
    torch.save(payload, f)


def load(path, file_format=FORMAT, what='Checkpoint',
         kind='a hetero-suite checkpoint'):
  """Reads a checkpoint's payload (or another tensor-only payload of
  `file_format`, e.g. a pretrained modular model's).

  Raises:
    ValueError: naming the file, if it is missing, corrupt, holds anything
      but tensors and plain data, or is not `kind`.
  """
  try:
    payload = torch.load(path, map_location='cpu', weights_only=True)
  except FileNotFoundError:
    raise ValueError(f'{what} {path!r} does not exist.') from None
  except Exception as err:  # pylint: disable=broad-except
    raise ValueError(f'{what} {path!r} is corrupt or not a tensor-only '
                     f'file: {type(err).__name__}: {err}'.strip()) from None
  if not isinstance(payload, dict) or payload.get('format') != file_format:
    raise ValueError(f'{path!r} is not {kind} (format {file_format}).')
  return payload


def check_fits(path, payload, state_names, action_names):
  """Raises ValueError naming `path` unless its names equal the task's."""
  for what, saved, wanted in (('state', payload['state_names'], state_names),
                              ('action', payload['action_names'],
                               action_names)):
    if list(saved) != list(wanted):
      raise ValueError(
          f'Checkpoint {path!r} (task {payload["task_id"]}) does not fit: '
          f'its {what} dims are {list(saved)}, the task has {list(wanted)}.')


def restore(path, agent):
  """Loads a checkpoint into `agent` after checking that it fits."""
  payload = load(path)
  check_fits(path, payload, agent.task.state_names, agent.task.action_names)
  if len(payload['seeds']) != agent.num_seeds:
    raise ValueError(f'Checkpoint {path!r} holds {len(payload["seeds"])} '
                     f'runs; the agent has {agent.num_seeds}.')
  try:
    agent.load_state_dict(payload['state'])
  except (KeyError, RuntimeError) as err:
    raise ValueError(f'Checkpoint {path!r} does not fit the agent: '
                     f'{err}') from None
  return payload
