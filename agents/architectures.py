"""The networks PPO is built from: the architecture seam.

`PPOConfig.architecture` names one; every agent built on PPO trains it
through the same loop, R runs at once with per-run weights:
- `mlp` (the default): Table II's MLP over the whole state
  (`networks.BatchedMLP`), a log std per action dim, a normaliser per dim;
- `smp`: SMP's shared modular policy over the arm's links
  (`agents.modular.smp`);
- `transformer`: a small transformer over the link tokens
  (`agents.modular.transformer`);
- the controls `mlp_featnorm`, `mlp_sharedstd` and
  `mlp_featnorm_sharedstd` (`MLPControl`): the MLP with the modular
  networks' per-feature normaliser, shared log std, or both.

The modular two read the links from the task's state names
(`agents.modular.links`), so one set of weights runs on any N-link arm;
they have one log std shared by all links (a per-dim std cannot carry over
to another number of links) and a normaliser per feature, shared across
links. Their sizes are their own constants (`smp.HIDDEN`,
`transformer.D_MODEL`, ...), not `hidden` and `num_layers`, which size
Table II's whole-body MLP.

An import path `my_pkg.my_module:MyArchitecture` names your own: an object
(or a class, built with no arguments) with `network(generators, task,
role, out_dim, out_gain, config) -> nn.Module`, `normalizer(num_seeds,
task)` and the bool `shared_log_std`. The module maps normalised
observations [R, B, obs_dim] to [R, B, out_dim], has `forward_runs(z,
runs)` for the runs `runs` alone, and holds one weight per run (the
generators: one per run, in run order).
"""

import difflib
import importlib

from agents import networks
from agents.modular import links
from agents.modular.smp import SMP
from agents.modular.transformer import Transformer
from agents.normalizer import FeatureNormalizer
from agents.normalizer import RunningNormalizer

ROLES = ('actor', 'critic')


class MLP:
  """Table II's MLP: the default, and every source model's."""

  name = 'mlp'
  shared_log_std = False

  def network(self, generators, task, role, out_dim, out_gain, config):
    del role
    return networks.BatchedMLP(generators, task.obs_dim, out_dim,
                               config.hidden, config.num_layers,
                               out_gain=out_gain)

  def normalizer(self, num_seeds, task):
    return RunningNormalizer(num_seeds, task.obs_dim)


class MLPControl(MLP):
  """Table II's MLP with one or both of the modular networks' two other
  choices: the control rows that tell the network's gain from theirs.

  - `mlp_featnorm`: the per-feature normaliser pooled across links
    (`FeatureNormalizer`, as `smp` and `transformer` have) in place of the
    per-dim one;
  - `mlp_sharedstd`: one log std shared by all action dims in place of
    one per dim;
  - `mlp_featnorm_sharedstd`: both.

  The MLP itself (its sizes, its whole-body input, its initialisation) is
  Table II's: only the named choice differs from `mlp`.
  """

  def __init__(self, name, feature_norm, shared_std):
    self.name = name
    self.feature_norm = feature_norm
    self.shared_log_std = shared_std

  def normalizer(self, num_seeds, task):
    if not self.feature_norm:
      return super().normalizer(num_seeds, task)
    layout = links.LinkLayout(task)
    return FeatureNormalizer(num_seeds, layout.dim_feature,
                             len(layout.feature_names))


class Modular:
  """A network over the arm's links (`cls`: `SMP` or `Transformer`)."""

  shared_log_std = True

  def __init__(self, name, cls):
    self.name, self.cls = name, cls

  def layout(self, task):
    """The task's `links.LinkLayout` (ValueError for a task without links)."""
    return links.LinkLayout(task)

  def network(self, generators, task, role, out_dim, out_gain, config):
    if role not in ROLES:
      raise ValueError(f'role must be one of {", ".join(ROLES)}, got '
                       f'{role!r}.')
    layout = self.layout(task)
    if role == 'critic':
      per_link = out_dim
    else:
      per_link, rest = divmod(out_dim, task.act_dim)
      if rest:
        raise ValueError(f'{self.name}: the actor gives heads x actions '
                         f'outputs, got {out_dim} for {task.act_dim} '
                         'actions.')
    del config  # Their sizes are their own (agents/modular).
    return self.cls(generators, layout, role, per_link, out_gain)

  def normalizer(self, num_seeds, task):
    layout = self.layout(task)
    return FeatureNormalizer(num_seeds, layout.dim_feature,
                             len(layout.feature_names))


ARCHITECTURES = {
    'mlp': MLP(), 'smp': Modular('smp', SMP),
    'transformer': Modular('transformer', Transformer),
    # The controls: the MLP with the modular networks' normaliser, std, both.
    'mlp_featnorm': MLPControl('mlp_featnorm', True, False),
    'mlp_sharedstd': MLPControl('mlp_sharedstd', False, True),
    'mlp_featnorm_sharedstd': MLPControl('mlp_featnorm_sharedstd', True,
                                         True),
}


def check_name(name) -> None:
  """Raises ValueError (one line, with did-you-mean) unless `name` is a
  shipped architecture or an import path."""
  if not isinstance(name, str) or not name:
    raise ValueError(f'PPOConfig.architecture must be one of '
                     f'{", ".join(ARCHITECTURES)} or an import path '
                     f"'my_pkg.my_module:MyArchitecture', got {name!r}.")
  if name in ARCHITECTURES or ':' in name:
    return
  close = difflib.get_close_matches(name.lower(), ARCHITECTURES, n=1,
                                    cutoff=0.6)
  hint = f'did you mean {close[0]}? ' if close else ''
  raise ValueError(f'Unknown PPOConfig.architecture {name!r}; {hint}valid: '
                   f'{", ".join(ARCHITECTURES)}, or an import path '
                   "'my_pkg.my_module:MyArchitecture'.")


def resolve(name):
  """The architecture `name` names (a shipped one, or an import path).

  Raises:
    ValueError: for an unknown name, or an import path that does not
      resolve to an architecture.
  """
  check_name(name)
  if name in ARCHITECTURES:
    return ARCHITECTURES[name]
  module_name, _, attr = name.partition(':')
  try:
    module = importlib.import_module(module_name)
  except ImportError as err:
    raise ValueError(f'Cannot import architecture module {module_name!r} '
                     f'from {name!r}: {err}.') from None
  found = getattr(module, attr, None)
  if isinstance(found, type):
    try:
      found = found()
    except TypeError as err:
      raise ValueError(f'{name!r} is a class that cannot be built with no '
                       f'arguments: {err}.') from None
  if not all(hasattr(found, k) for k in ('network', 'normalizer',
                                          'shared_log_std')):
    raise ValueError(f'{name!r} is not an architecture (an object with '
                     'network, normalizer and shared_log_std).')
  return found
