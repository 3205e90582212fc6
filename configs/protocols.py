"""The study's protocols: named sets of config values, checked by the launcher.

- `paper`: what the paper's equations say. Every method's advantage is the
  one-step TD error, eq. (7) for PPO and eqs. (11)-(12) for A_T and A_S, and
  the critic learns one-step targets r + gamma V(s'), eq. (15): GAE with
  lambda = 0 is exactly that, so alpha = 0 is PPO in the paper's own form.
  The settings the paper leaves open (observation normalisation, advantage
  standardisation, whether the time limit is terminal, batch size, epochs
  and minibatches) are to be chosen by calibrating PPO alone against the
  paper's PPO rows (`python -m launch.calibrate`). That search is committed
  in `baselines/calibration/`; no setting met its goal, so they keep the
  `gae` protocol's values (docs/protocols.md).
- `gae`: GAE(0.95) for every method, CleanRL's PPO: the protocol of the
  reference scores in `baselines/scores/`.
- `custom`: no values are checked (any override of a protocol's key).

Choose one with the config string: `--config=configs/insert4.py:paper`.
"""

PROTOCOLS = {
    'paper': {'ppo.gae_lambda': 0.0},
    'gae': {'ppo.gae_lambda': 0.95},
    'custom': {},
}
DEFAULT = 'paper'


def _get(config, dotted):
  value = config
  for part in dotted.split('.'):
    value = value[part]
  return value


def _set(config, dotted, value):
  *parents, last = dotted.split('.')
  for part in parents:
    config = config[part]
  config[last] = value


def check_name(name):
  """Raises ValueError for an unknown protocol, listing the valid ones."""
  if name not in PROTOCOLS:
    raise ValueError(f'Unknown protocol {name!r}; valid: '
                     f'{", ".join(PROTOCOLS)}.')


def apply(config, name):
  """Sets `config.protocol` and the protocol's values on `config`."""
  check_name(name)
  config.protocol = name
  for key, value in PROTOCOLS[name].items():
    _set(config, key, value)
  return config


def check(config):
  """Checks that `config` holds its protocol's values.

  Raises:
    ValueError: naming the key, both values and how to choose another
      protocol.
  """
  name = config['protocol']
  check_name(name)
  for key, value in PROTOCOLS[name].items():
    if _get(config, key) != value:
      raise ValueError(
          f'protocol {name!r} sets {key} = {value!r}, but the config has '
          f'{_get(config, key)!r}; choose the protocol with '
          '--config=configs/<experiment>.py:<protocol>, or set '
          '--config.protocol=custom.')
