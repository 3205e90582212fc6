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
- `authors`: the PPO of the PTF authors' code (tianpeiyang/PTF_code,
  `run/run_ppo.py`, `alg/PPO.py`), on which the paper says its compared
  algorithms run, with Table II's sizes (three layers of 64, learning rate
  1e-3, gamma 0.99; the authors' code has one layer of 20 and 3e-4). One
  env per run; a run updates when its segment has M = `ppo.rollout_length`
  steps (the authors' `batch_size`: 32) or its episode ends, with one
  gradient step (`ppo.loop = 'segments'`). The critic's target is the
  segment's discounted return, bootstrapped from V(s') unless the segment
  ended at a terminal state (GAE with lambda = 1 over the segment), and the
  actor's advantage is that return minus V(s), not standardised. The
  authors' policy head (mean tanh, std softplus), entropy coefficient 0.01,
  no gradient clipping. Their two Adams (actor, critic) are one Adam on the
  sum of both losses here: the same update (`PPO._update_segments`); the
  critic's loss is their plain mean square (`vf_coef` 2 on our half mean
  square). Left free, to calibrate against the paper's PPO rows: M,
  observation normalisation (the authors have none) and what the episode
  budget counts (`config.budget_unit`). APGT reads eq. (13) as a blend of
  A_T and A_S of this same form, each critic with its own V(s) and
  bootstrap V(s') and the target's rewards, each run selecting on its own
  archive at its own updates; PTF distils within each run's segment
  update. The four baselines do not run on this loop yet.
- `custom`: no values are checked (any override of a protocol's key).

Choose one with the config string: `--config=configs/insert4.py:paper`.
"""

PROTOCOLS = {
    'paper': {'ppo.gae_lambda': 0.0},
    'gae': {'ppo.gae_lambda': 0.95},
    'authors': {'ppo.loop': 'segments', 'ppo.num_envs': 1,
                'ppo.update_epochs': 1, 'ppo.num_minibatches': 1,
                'ppo.gae_lambda': 1.0, 'ppo.norm_adv': False,
                'ppo.norm_obs': False, 'ppo.ent_coef': 0.01,
                'ppo.max_grad_norm': 0.0, 'ppo.vf_coef': 2.0,
                'ppo.policy_head': 'tanh_softplus',
                'ppo.rollout_length': 32},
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


# Values a protocol sets as its default but leaves free: the checks skip
# them (the calibration searches over them).
FREE = {'authors': ('ppo.norm_obs', 'ppo.rollout_length')}


def check(config):
  """Checks that `config` holds its protocol's values.

  Raises:
    ValueError: naming the key, both values and how to choose another
      protocol.
  """
  name = config['protocol']
  check_name(name)
  for key, value in PROTOCOLS[name].items():
    if key not in FREE.get(name, ()) and _get(config, key) != value:
      raise ValueError(
          f'protocol {name!r} sets {key} = {value!r}, but the config has '
          f'{_get(config, key)!r}; choose the protocol with '
          '--config=configs/<experiment>.py:<protocol>, or set '
          '--config.protocol=custom.')
