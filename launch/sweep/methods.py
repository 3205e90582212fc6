"""Method names in configs, and which agent each resolves to.

`ppo` is PPO; `apgt_a<alpha>` is the paper's adaptive policy-gradient
transfer agent with transfer weight alpha (eq. 13), e.g. `apgt_a0.5`; `ptf`
is PTF; `finetune`, `kickstart`, `source_policy`, `distill` and `shaping`
are the baseline transfer methods (docs/agents.md); `ppo_smp`,
`modular_zeroshot_smp`, `modular_finetune_smp` and `modular_critic_smp` (and
`_transformer`) the modular family's; any registered agent name or import
path (`pkg.module:Agent`) works too. A method built on PPO trains another
network as `METHOD@NETWORK` (`apgt_a0.5@smp`, `ppo@mlp_featnorm`,
`ppo@mynet:DeepSets`), and a sweep's `ppo.architecture` names the network
of every method that does not carry one: the name then carries it
(`launch.scoring.names`), so that a row is its method and its network. What an agent is handed follows
its factory's signature (the contract in `agents/core.py`): `sources` if it
takes them, and its config section as `options` (`config.apgt`,
`config.ptf`, the baseline's own section such as `config.finetune`, or
`config.agent` for any other agent).
"""

import dataclasses
import difflib
import re
from typing import Any, Dict, Optional

import agents
from agents import architectures
from launch.scoring import names as names_lib

PAPER_METHODS = ('ppo', 'apgt_a0.25', 'apgt_a0.5', 'apgt_a0.75', 'apgt_a1',
                 'ptf')
# The baseline transfer methods, each with a config section of its name.
BASELINE_METHODS = ('finetune', 'kickstart', 'source_policy', 'distill',
                    'shaping')
# The modular family (agents/modular): PPO with a modular architecture from
# scratch, and a pretrained modular network zero-shot and fine-tuned, each
# under the name of its architecture.
# modular_critic: a fresh actor over the pretrained critic and normaliser.
MODULAR_METHODS = tuple(
    f'{kind}_{arch}' for kind in ('ppo', 'modular_zeroshot', 'modular_finetune',
                                  'modular_critic')
    for arch in ('smp', 'transformer'))
_MODULAR = names_lib.MODULAR
_APGT = re.compile(r'^apgt_a(\d+(?:\.\d+)?)$')
# A number with a leading zero (`05`, `025`, `01`) is no number anyone
# writes: it is `0.5` with the dot left out, so it is never read as 5.
_LEADING_ZERO = re.compile(r'^0\d')
_VALID = ('ppo, apgt_a<alpha> (alpha in [0, 1]), ptf, '
          + ', '.join(BASELINE_METHODS)
          + ', {ppo,modular_zeroshot,modular_finetune,modular_critic}_'
          '{smp,transformer}, METHOD@NETWORK')


@dataclasses.dataclass(frozen=True)
class Method:
  """A config's method name resolved to an agent.

  Attributes:
    name: as in the config, e.g. `apgt_a0.5`.
    agent: the registered agent name or import path, e.g. `apgt`.
    kwargs: extra keyword arguments of the agent factory, e.g. alpha.
    options_key: the config section handed to the agent as `options`
      (`apgt`, `ptf`, a baseline's own such as `finetune`, `modular` for
      the pretrained modular methods, or `agent`), or
      None (PPO has no section of its own).
    network: the network it trains (`PPOConfig.architecture`): `mlp`,
      `smp`, `transformer`, a control such as `mlp_featnorm`, or an
      import path; the name carries any but `mlp` (`launch.scoring.names`).
  """

  name: str
  agent: str
  kwargs: Dict[str, Any]
  options_key: Optional[str]
  network: str = names_lib.DEFAULT_NETWORK

  @property
  def factory(self):
    """The agent factory (imports an import path's module)."""
    return agents.resolve(self.agent)

  @property
  def uses_sources(self) -> bool:
    """Whether the factory takes `sources` (the launcher then passes them)."""
    return agents.core.accepts(self.factory, 'sources')


def _dotted(digits):
  """`apgt_a0.5` for the digits `05` or `5`: what a dotless alpha out of
  [0, 1] most likely meant (the dot left out after the leading 0, or the
  `0.` left out)."""
  text = f'{digits[0]}.{digits[1:]}' if digits[0] == '0' else f'0.{digits}'
  return f'apgt_a{float(text):g}'


def _suggestions(name):
  """Close valid names for a typo: the paper's methods, the baselines and
  the registered agents, compared case-blind (`PPO` is ppo)."""
  names = tuple(n for n in dict.fromkeys(
      PAPER_METHODS + BASELINE_METHODS + MODULAR_METHODS
      + agents.registered_names())
                if n not in names_lib.BARE_MODULAR)
  lower = name.lower()
  if lower in names:
    return [lower]
  return difflib.get_close_matches(lower, names, n=3, cutoff=0.6)


def parse(name: str, architecture: Optional[str] = None) -> Method:
  """Resolves a method name, and names it with its network.

  Args:
    name: as in `config.methods`, e.g. `apgt_a0.5` or `apgt_a0.5@smp`.
    architecture: the sweep's `ppo.architecture`: the network of a method
      whose name carries none (default: the MLP). A name's own network wins
      (`ppo_smp` trains SMP whatever the sweep's is).

  Returns:
    The method, its `name` carrying its network (`apgt_a0.5@smp`; `ppo_smp`
    for PPO on SMP; the bare name on the MLP).

  Raises:
    ValueError: for a name that is neither a paper method, a registered
      agent, nor an import path (one line with the close names, or the
      valid ones when none is close), or a network on a method that names
      its own.
  """
  base, sep, network = name.partition(names_lib.SEPARATOR)
  if sep or (architecture and architecture != names_lib.DEFAULT_NETWORK):
    own = _parse(base)
    if sep:
      try:
        architectures.check_name(network)
      except ValueError as err:
        raise ValueError(f'Method {name!r}: {err}') from None
    if own.network != names_lib.DEFAULT_NETWORK or own.agent in (
        names_lib.BARE_MODULAR):
      if sep:
        raise ValueError(
            f'Method {name!r}: {base} trains its own network '
            f'({own.network}); give {base} alone, or a method built on PPO '
            'with @NETWORK (e.g. apgt_a0.5@smp).')
      return own  # Its own network wins over the sweep's.
    network = network if sep else architecture
    canonical = names_lib.with_network(base, network)
    if canonical != base and base == 'ppo' and (
        network in names_lib.MODULAR_NETWORKS):
      return _parse(canonical)  # `ppo@smp` is `ppo_smp`.
    kwargs = dict(own.kwargs)
    if own.agent == 'ppo' and network != names_lib.DEFAULT_NETWORK:
      kwargs['architecture'] = network
    return dataclasses.replace(own, name=canonical, kwargs=kwargs,
                               network=network)
  return _parse(name)


def _parse(name: str) -> Method:
  """`parse` of a name without `@`, on the network its name says."""
  match = _APGT.match(name)
  if match:
    number = match.group(1)
    alpha = float(number)
    if _LEADING_ZERO.match(number) or (
        '.' not in number and not 0.0 <= alpha <= 1.0):
      # `apgt_a05`: a typo, not alpha 5.
      raise ValueError(
          f'Unknown method {name!r}; did you mean '
          f'{_dotted(number.replace(".", ""))}? (in apgt_a<alpha>, alpha '
          'must be in [0, 1])')
    if not 0.0 <= alpha <= 1.0:
      raise ValueError(f'Method {name!r}: alpha must be in [0, 1].')
    return Method(name, 'apgt', {'alpha': alpha}, 'apgt')
  match = _MODULAR.match(name)
  if match:
    kind, arch = match.groups()
    if kind == 'ppo':  # PPO with the architecture, from scratch.
      return Method(name, 'ppo', {'architecture': arch}, None, arch)
    return Method(name, kind, {'architecture': arch}, 'modular', arch)
  if name in names_lib.BARE_MODULAR:
    # The agents themselves: their architecture's default (smp).
    return Method(name, name, {}, 'modular', 'smp')
  if name in ('ptf', 'apgt') + BASELINE_METHODS:
    # `apgt` alone: the agent's default alpha.
    return Method(name, name, {}, name)
  if name == 'ppo':
    return Method(name, name, {}, None)
  if name in agents.registered_names() or ':' in name:
    return Method(name, name, {}, 'agent')
  close = _suggestions(name)
  if close:
    raise ValueError(f'Unknown method {name!r}; did you mean '
                     f'{" or ".join(close)}?')
  others = [n for n in agents.registered_names()
            if n not in PAPER_METHODS + BASELINE_METHODS + ('apgt',)
            + names_lib.BARE_MODULAR]
  registered = f', registered agents {", ".join(others)}' if others else ''
  raise ValueError(
      f'Unknown method {name!r}; valid: {_VALID}{registered}, or an import '
      "path 'pkg.module:Agent'.")
