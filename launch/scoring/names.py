"""A row's identity: its method and the network it trains, read from its name.

A method trained on a network other than Table II's MLP carries the network
in its name, everywhere a name goes (job names, run records, reports,
verdicts, the board and the commands they suggest): `apgt_a0.5@smp`,
`ppo@mlp_featnorm`, `ppo@mynet:DeepSets`. The modular family's names carry
theirs already (`ppo_smp`, `modular_finetune_transformer`); `ppo@smp` and
`ppo@transformer` are read as `ppo_smp` and `ppo_transformer`, the names
the shipped rows and every workdir made before `@` have.

These are string functions, torch-free, so that the judging commands
(`launch.leaderboard`, `launch.report`) read a row's network without
importing the agents; `launch.sweep.methods` resolves a name to its agent.
"""

import re

SEPARATOR = '@'
DEFAULT_NETWORK = 'mlp'
# Networks shipped with their own name in the modular family's methods.
MODULAR_NETWORKS = ('smp', 'transformer')
MODULAR = re.compile(r'^(ppo|modular_zeroshot|modular_finetune|'
                     r'modular_critic)_(smp|transformer)$')
# The bare agents of the modular family: their architecture's default.
BARE_MODULAR = ('modular_finetune', 'modular_zeroshot', 'modular_critic')


def split(name: str):
  """`(base, network)` of a method name: `apgt_a0.5@smp` -> ('apgt_a0.5',
  'smp'); `ppo_smp` -> ('ppo_smp', 'smp'); `ppo` -> ('ppo', 'mlp')."""
  base, sep, network = name.partition(SEPARATOR)
  if sep:
    return base, network
  match = MODULAR.match(name)
  if match:
    return name, match.group(2)
  if name in BARE_MODULAR:
    return name, 'smp'
  return name, DEFAULT_NETWORK


def network_of(name: str) -> str:
  """The network `name` trains (`mlp` where the name says none)."""
  return split(name)[1]


def with_network(base: str, network: str) -> str:
  """The name of `base` on `network`: `base` itself on the MLP, the
  modular family's own name for `ppo` on smp or transformer, else
  `base@network`."""
  if not network or network == DEFAULT_NETWORK:
    return base
  if base == 'ppo' and network in MODULAR_NETWORKS:
    return f'ppo_{network}'
  return f'{base}{SEPARATOR}{network}'


def same_network_ppo(name: str) -> str:
  """PPO on the network `name` trains: what a row is judged against in
  "vs PPO on the same network" (`ppo` for an MLP row, `ppo_smp` for
  `apgt_a0.5@smp` and `modular_finetune_smp`)."""
  return with_network('ppo', network_of(name))


def command_flags(name: str):
  """The launcher flags that train `name`: `--config.methods=NAME`, and
  for a network named by `@`, `--config.ppo.architecture=NETWORK` with the
  base method (the two are the same row: a method takes the sweep's
  `ppo.architecture` as its network)."""
  base, sep, network = name.partition(SEPARATOR)
  if not sep:
    return [f'--config.methods={name}']
  return [f'--config.ppo.architecture={network}', f'--config.methods={base}']
