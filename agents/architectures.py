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
import importlib.util
import inspect
import os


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


# The contract an import path must meet (the module docstring), as the
# messages name it.
CONTRACT = ('network', 'normalizer', 'shared_log_std')
_CALLS = {'network': ('generators', 'task', 'role', 'out_dim', 'out_gain',
                      'config'),
          'normalizer': ('num_seeds', 'task')}
_CONTRACT_TEXT = ('network(generators, task, role, out_dim, out_gain, '
                  'config), normalizer(num_seeds, task) and the bool '
                  'shared_log_std')
_IMPORT_PATH = "'my_pkg.my_module:MyArchitecture'"
# What PPO calls on the normaliser an architecture builds.
NORMALIZER_METHODS = ('update', 'normalize', 'state_dict', 'load_state_dict')


def one_line(text) -> str:
  """`text` with its whitespace runs (newlines too) as single spaces: torch's
  and numpy's messages span lines, and a refusal is one line."""
  return ' '.join(str(text).split())


def check_name(name) -> None:
  """Raises ValueError (one line, with did-you-mean) unless `name` is a
  shipped architecture or an import path `module:Attribute`."""
  if not isinstance(name, str) or not name:
    raise ValueError(f'PPOConfig.architecture must be one of '
                     f'{", ".join(ARCHITECTURES)} or an import path '
                     f'{_IMPORT_PATH}, got {name!r}.')
  if name in ARCHITECTURES:
    return
  if ':' in name:
    module_name, _, attr = name.partition(':')
    # Checked here, not at import: `mynet:` or `my.net:A.B` would otherwise
    # surface as a missing module or attribute that is not the real fault.
    if not (all(p.isidentifier() for p in module_name.split('.'))
            and attr.isidentifier()):
      raise ValueError(f'PPOConfig.architecture {name!r} is not an import '
                       f'path: give module:Attribute, e.g. {_IMPORT_PATH}, '
                       f'or one of {", ".join(ARCHITECTURES)}.')
    return
  close = difflib.get_close_matches(name.lower(), ARCHITECTURES, n=1,
                                    cutoff=0.6)
  hint = f'did you mean {close[0]}? ' if close else ''
  raise ValueError(f'Unknown PPOConfig.architecture {name!r}; {hint}valid: '
                   f'{", ".join(ARCHITECTURES)}, or an import path '
                   f'{_IMPORT_PATH}.')


def _import(name, module_name):
  """The module of the import path `name`; ValueError that tells a module
  not found (where to put it) from one that fails on an import of its own."""
  try:
    return importlib.import_module(module_name)
  except ImportError as err:
    parts = module_name.split('.')
    itself = {'.'.join(parts[:i]) for i in range(1, len(parts) + 1)}
    if isinstance(err, ModuleNotFoundError) and err.name in itself:
      path = os.path.join(*parts) + '.py'
      raise ValueError(
          f'Cannot import architecture module {module_name!r} from {name!r}: '
          f'{one_line(err)} (run from the folder that holds {path}, or add '
          'it to PYTHONPATH).') from None
    # The module was found but an import inside it failed: where it was
    # found says which file to fix, `err` what it could not import.
    try:
      spec = importlib.util.find_spec(module_name)
      where = f' ({spec.origin})' if spec and spec.origin else ''
    except Exception:  # pylint: disable=broad-except
      where = ''
    raise ValueError(
        f'Cannot import architecture module {module_name!r} from {name!r}: '
        f'the module{where} was found, but an import inside it failed: '
        f'{type(err).__name__}: {one_line(err)}.') from None


def _looks_like_architecture(obj, module) -> bool:
  """Whether `obj` (a name of `module`) has the contract's parts; a class
  only if `module` defines it (not one it imports, such as `MLP`)."""
  if isinstance(obj, type) and obj.__module__ != module.__name__:
    return False
  return all(hasattr(obj, k) for k in CONTRACT)


def _missing_attribute(name, module, attr) -> str:
  """The message for an import path whose module has no `attr`: the close
  name (architectures first, then any public name) and the valid ones."""
  public = sorted(k for k in vars(module) if not k.startswith('_'))
  found = [k for k in public
           if _looks_like_architecture(vars(module)[k], module)]
  close = None
  for pool in (found, public):  # Case-blind: `deepsets` finds DeepSets.
    lower = {k.lower(): k for k in pool}
    match = difflib.get_close_matches(attr.lower(), lower, n=1, cutoff=0.6)
    if match:
      close = lower[match[0]]
      break
  text = (f'Architecture {name!r}: module {module.__name__} has no {attr}'
          + (f'; did you mean {close}?' if close else '.'))
  if found:
    return text + f' Its architectures: {", ".join(found)}.'
  return text + (f' It defines no architecture (an object or class with '
                 f'{_CONTRACT_TEXT}; see agents/architectures.py).')


def _check_parts(name, found) -> None:
  """ValueError naming every part of the contract `found` lacks or breaks
  (a missing part, a call it cannot take, a non-bool shared_log_std)."""
  missing = [k for k in CONTRACT if not hasattr(found, k)]
  if missing:
    raise ValueError(f'{name!r} is not an architecture: it has no '
                     f'{", ".join(missing)} (an architecture has '
                     f'{_CONTRACT_TEXT}; see agents/architectures.py).')
  problems = []
  for part, params in _CALLS.items():
    call = getattr(found, part)
    if not callable(call):
      problems.append(f'{part} is not callable')
      continue
    try:
      signature = inspect.signature(call)
    except (TypeError, ValueError):  # A builtin: nothing to check it by.
      continue
    try:
      signature.bind(*params)
    except TypeError as err:
      problems.append(f'{part}() cannot be called as {part}('
                      f'{", ".join(params)}): {one_line(err)}')
  if not isinstance(found.shared_log_std, bool):
    problems.append(f'shared_log_std must be a bool, got '
                    f'{found.shared_log_std!r}')
  if problems:
    raise ValueError(f'Architecture {name!r} breaks the architecture '
                     f'contract (agents/architectures.py): '
                     f'{"; ".join(problems)}.')


def resolve(name):
  """The architecture `name` names (a shipped one, or an import path).

  Raises:
    ValueError: one line, for an unknown name, a module that cannot be
      imported (not found, or failing on an import of its own), a missing
      attribute (with the close name and the module's architectures), or
      an object that lacks or breaks part of the contract.
  """
  check_name(name)
  if name in ARCHITECTURES:
    return ARCHITECTURES[name]
  module_name, _, attr = name.partition(':')
  module = _import(name, module_name)
  if not hasattr(module, attr):
    raise ValueError(_missing_attribute(name, module, attr))
  found = getattr(module, attr)
  if isinstance(found, type):
    try:
      found = found()
    except TypeError as err:
      raise ValueError(f'{name!r} is a class that cannot be built with no '
                       f'arguments: {one_line(err)}.') from None
  _check_parts(name, found)
  return found
