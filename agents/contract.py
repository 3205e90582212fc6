"""The architecture contract checked by running a network once, before a
sweep starts (`launch.sweep.experiment.check_agents`).

`agents.architectures.resolve` checks that a named architecture has the
contract's parts and call signatures; `check_networks` here runs the
networks PPO built from it, as PPO calls them, and checks their output
shapes, so that a plugged-in network that breaks the contract is one line
before anything is written, not a traceback inside the first update.
"""

import numpy as np
import torch

from agents.architectures import NORMALIZER_METHODS
from agents.architectures import one_line


def _shape(shape) -> str:
  return f'[{", ".join(str(int(d)) for d in shape)}]'


def _check_output(what, call, given, want):
  """Runs `call` and checks that it gives a tensor of shape `want`.

  Returns:
    None, or the one-line fault: `what` and the shape `given` it was
    handed, named in it.
  """
  try:
    out = call()
  except Exception as err:  # pylint: disable=broad-except
    # A network's own fault on the documented call: any exception.
    return (f'{what} raised {type(err).__name__} on {_shape(given)} '
            f'observations: {one_line(err)}')
  if not isinstance(out, torch.Tensor):
    return (f'{what} gave a {type(out).__name__} for {_shape(given)} '
            f'observations, want a tensor {_shape(want)}')
  if tuple(out.shape) != tuple(want):
    return (f'{what} gave {_shape(out.shape)} for {_shape(given)} '
            f'observations, want {_shape(want)}')
  return None


def check_networks(name, task, actor, critic, actor_dim, num_runs,
                   normalizer=None, batch=4) -> None:
  """Runs an agent's networks once as PPO calls them and checks the shapes.

  The pre-start check (`launch.sweep.experiment.check_agents`): a network that
  breaks the contract fails here, in one line, instead of inside the first
  update of a sweep that has already written its workdir. On `batch`
  observations of zeros per run (through `normalizer`, as PPO normalises
  them, if given), it checks that
  - the normaliser gives [R, B, obs_dim], and [U, B, obs_dim] for the runs
    `runs` alone, and has what PPO calls (`update`, `normalize`,
    `state_dict`, `load_state_dict`);
  - `actor(z)` gives [R, B, actor_dim] and `critic(z)` [R, B, 1];
  - each has `forward_runs(z, runs)`, which gives [U, B, out_dim] for the
    U runs `runs` (the last run alone: a proper subset where R >= 2, so
    that a `forward_runs` that ignores `runs` is caught).

  Args:
    name: the architecture's name, as the message names it.
    task: the target's `agents.TaskInfo` (its obs_dim).
    actor: the actor module ([R, B, obs_dim] -> [R, B, actor_dim]).
    critic: the critic module ([R, B, obs_dim] -> [R, B, 1]).
    actor_dim: the actor's out_dim: act_dim for PPO's Gaussian head, 2 *
      act_dim for the tanh-softplus head.
    num_runs: R, the runs the networks were built for.
    normalizer: the normaliser the architecture built, or None where
      observations are not normalised (`PPOConfig.norm_obs` False).
    batch: B, observations per run.

  Raises:
    ValueError: one line, `the network NAME breaks the architecture
      contract (agents/architectures.py): ...` with the shapes given and
      wanted, or the exception the network raised.
  """
  obs_dim = task.obs_dim
  raw = np.zeros((num_runs, batch, obs_dim))
  runs = np.array([num_runs - 1])
  fault = None
  z, z_runs = raw, raw[runs]
  if normalizer is not None:
    lacking = [k for k in NORMALIZER_METHODS if not hasattr(normalizer, k)]
    if lacking:
      fault = (f'its normaliser has no {", ".join(lacking)} (PPO calls '
               f'{", ".join(NORMALIZER_METHODS)}, as agents.normalizer.'
               'RunningNormalizer has)')
    else:
      try:
        z = np.asarray(normalizer.normalize(raw))
        z_runs = np.asarray(normalizer.normalize(raw[runs], runs))
      except Exception as err:  # pylint: disable=broad-except
        fault = (f'its normaliser raised {type(err).__name__} on '
                 f'{_shape(raw.shape)} observations: {one_line(err)}')
      else:
        for got, want, what in ((z, raw.shape, 'normalize(obs)'),
                                (z_runs, raw[runs].shape,
                                 f'normalize(obs, runs={runs.tolist()})')):
          if fault is None and got.shape != want:
            fault = (f'its normaliser\'s {what} gave {_shape(got.shape)} for '
                     f'{_shape(want)} observations, want {_shape(want)}')
  if fault is None:
    z = torch.as_tensor(z, dtype=torch.float32)
    z_runs = torch.as_tensor(z_runs, dtype=torch.float32)
    runs_t = torch.as_tensor(runs)
    with torch.no_grad():
      for role, net, out_dim in (('actor', actor, actor_dim),
                                 ('critic', critic, 1)):
        fault = _check_output(f'the {role}', lambda n=net: n(z), z.shape,
                              (num_runs, batch, out_dim))
        if fault:
          break
        forward_runs = getattr(net, 'forward_runs', None)
        if not callable(forward_runs):
          fault = (f'the {role} ({type(net).__name__}) has no '
                   'forward_runs(z, runs) (the networks of the runs `runs` '
                   'alone: z [U, B, obs_dim] -> [U, B, out_dim])')
          break
        fault = _check_output(
            f'the {role}\'s forward_runs(z, runs={runs.tolist()})',
            lambda f=forward_runs: f(z_runs, runs_t), z_runs.shape,
            (len(runs), batch, out_dim))
        if fault:
          break
  if fault:
    raise ValueError(f'the network {name} breaks the architecture contract '
                     f'(agents/architectures.py): {fault}.')
