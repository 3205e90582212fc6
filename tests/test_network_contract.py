"""A plugged-in network is checked against the architecture contract before
a sweep starts: its output shapes, `forward_runs`, and the import path that
names it, each fault as one line naming the contract (issue 35)."""

import os
import subprocess
import sys

import pytest
import torch
from torch import nn

from agents import architectures
from agents import contract
from agents import networks
from agents.ppo import PPOConfig
from launch.sweep import experiment
from launch.sweep import driver as sweep
from tests.test_launch import ROOT, _tiny

# reacher3/g: 11 observation dims, 3 actions.
TASK = experiment.task_info('reacher3/g')
RUNS = 2
CONTRACT = ('the network net:X breaks the architecture contract '
            r'\(agents/architectures.py\): ')

# The scratch module of the plug-ins below, as a user writes it.
PLUGINS = '''"""A user's networks, right and wrong."""

from agents import architectures
from agents import networks


class DeepSets(architectures.MLP):
  """The MLP by another name: meets the contract."""


class Bad(architectures.MLP):
  """An actor and a critic of 48 outputs, whatever out_dim asks for."""

  def network(self, generators, task, role, out_dim, out_gain, config):
    return networks.BatchedMLP(generators, task.obs_dim, 48, 16, 2)


class Breaks(architectures.MLP):
  """A network that fails while it is built."""

  def network(self, generators, task, role, out_dim, out_gain, config):
    raise RuntimeError('no layers for ' + role)


class TooFew(architectures.MLP):
  """A network() that does not take the documented call."""

  def network(self, generators, task):
    return None


class Partial:
  network = None


def make_agent(task, seeds, config=None):
  """A plug-in agent with other internals: an actor, but no critic."""
  del task, seeds, config
  return Other()


class Other:
  actor = None
'''


@pytest.fixture(name='plugins')
def fixture_plugins(tmp_path, monkeypatch):
  """The module `plugins` (PLUGINS), importable for the test's duration."""
  (tmp_path / 'plugins.py').write_text(PLUGINS)
  monkeypatch.syspath_prepend(str(tmp_path))
  yield tmp_path
  for name in ('plugins', 'inner_fails'):
    sys.modules.pop(name, None)


def _mlp(out_dim, runs=RUNS):
  generators = [torch.Generator().manual_seed(s) for s in range(runs)]
  return networks.BatchedMLP(generators, TASK.obs_dim, out_dim, 16, 2)


def _check(actor, critic, actor_dim=TASK.act_dim, normalizer=None):
  contract.check_networks('net:X', TASK, actor, critic, actor_dim,
                               RUNS, normalizer)


class NoForwardRuns(nn.Module):
  """A network with a forward and no forward_runs."""

  def __init__(self, out_dim):
    super().__init__()
    self.net = _mlp(out_dim)

  def forward(self, z):
    return self.net(z)


class NeedsMask(NoForwardRuns):
  """A forward that wants an argument the contract does not give."""

  def forward(self, z, mask):  # pylint: disable=arguments-differ
    return self.net(z) * mask


class AllRuns(NoForwardRuns):
  """A forward_runs that ignores `runs`: every run's output, not theirs."""

  def forward_runs(self, z, runs):
    del z, runs
    return self.net(torch.zeros(RUNS, 4, TASK.obs_dim))


# -- the networks' shapes and calls (the library check) ---------------------


@pytest.mark.parametrize('name, head', [('mlp', 'gaussian'),
                                        ('smp', 'gaussian'),
                                        ('mlp', 'tanh_softplus'),
                                        ('plugins:DeepSets', 'gaussian')])
def test_networks_that_meet_the_contract_pass(plugins, name, head):
  del plugins
  cfg = PPOConfig(architecture=name, policy_head=head)
  arch = architectures.resolve(name)
  heads = 2 if head == 'tanh_softplus' else 1
  generators = [torch.Generator().manual_seed(s) for s in range(RUNS)]
  actor = arch.network(generators, TASK, 'actor', heads * TASK.act_dim,
                       0.01, cfg)
  critic = arch.network(generators, TASK, 'critic', 1, 1.0, cfg)
  contract.check_networks(name, TASK, actor, critic,
                               heads * TASK.act_dim, RUNS,
                               arch.normalizer(RUNS, TASK))


def test_a_wrong_actor_shape_names_the_shapes():
  with pytest.raises(ValueError, match=CONTRACT + r'the actor gave \[2, 4, '
                     r'48\] for \[2, 4, 11\] observations, want \[2, 4, 3\]'
                     r'\.$'):
    _check(_mlp(48), _mlp(1))


def test_the_tanh_softplus_head_wants_twice_the_actions():
  with pytest.raises(ValueError, match=r'the actor gave \[2, 4, 3\] for '
                     r'\[2, 4, 11\] observations, want \[2, 4, 6\]'):
    _check(_mlp(3), _mlp(1), actor_dim=2 * TASK.act_dim)


def test_a_wrong_critic_shape_names_the_shapes():
  with pytest.raises(ValueError, match=CONTRACT + r'the critic gave \[2, 4, '
                     r'2\] for \[2, 4, 11\] observations, want \[2, 4, 1\]'):
    _check(_mlp(3), _mlp(2))


def test_a_forward_that_raises_is_named_with_its_error():
  with pytest.raises(ValueError, match=CONTRACT + r'the actor raised '
                     r'TypeError on \[2, 4, 11\] observations: .*mask') as err:
    _check(NeedsMask(3), _mlp(1))
  assert '\n' not in str(err.value)


def test_a_missing_forward_runs_is_named():
  with pytest.raises(ValueError, match=CONTRACT + r'the critic '
                     r'\(NoForwardRuns\) has no forward_runs\(z, runs\)'):
    _check(_mlp(3), NoForwardRuns(1))


def test_a_forward_runs_that_ignores_runs_is_caught():
  # Run 1 alone: [1, 4, ...] in, [1, 4, 3] out, not every run's.
  with pytest.raises(ValueError, match=CONTRACT + r"the actor's forward_runs"
                     r'\(z, runs=\[1\]\) gave \[2, 4, 3\] for \[1, 4, 11\] '
                     r'observations, want \[1, 4, 3\]'):
    _check(AllRuns(3), _mlp(1))


def test_a_normaliser_without_what_ppo_calls_is_named():
  with pytest.raises(ValueError, match=CONTRACT + 'its normaliser has no '
                     'update, state_dict, load_state_dict'):
    _check(_mlp(3), _mlp(1), normalizer=type('N', (), {'normalize': None})())


# -- the import path -----------------------------------------------------------


def test_a_missing_class_offers_the_close_name(plugins):
  del plugins
  for typo in ('DeepSet', 'deepsets'):
    with pytest.raises(ValueError) as err:
      architectures.resolve(f'plugins:{typo}')
    assert str(err.value) == (
        f"Architecture 'plugins:{typo}': module plugins has no {typo}; did "
        'you mean DeepSets? Its architectures: Bad, Breaks, DeepSets, '
        'TooFew.')
  with pytest.raises(ValueError, match='has no Resnet. Its architectures: '
                     'Bad, Breaks, DeepSets, TooFew.$'):
    architectures.resolve('plugins:Resnet')


def test_an_object_lacking_parts_of_the_contract_names_them(plugins):
  del plugins
  with pytest.raises(ValueError, match="'plugins:Partial' is not an "
                     'architecture: it has no normalizer, shared_log_std '
                     r'\(an architecture has network\(generators, task, '):
    architectures.resolve('plugins:Partial')
  with pytest.raises(ValueError, match=r"'plugins:TooFew' breaks the "
                     r'architecture contract .*network\(\) cannot be called '
                     r'as network\(generators, task, role, out_dim, out_gain, '
                     r'config\): too many positional arguments'):
    architectures.resolve('plugins:TooFew')


@pytest.mark.parametrize('name, path', [
    ('no_such_net:DeepSets', 'no_such_net.py'),
    ('no_such_pkg.nets:DeepSets', os.path.join('no_such_pkg', 'nets.py'))])
def test_a_module_not_found_says_where_to_run_from(name, path):
  module = name.split(':')[0]
  with pytest.raises(ValueError) as err:
    architectures.resolve(name)
  assert str(err.value) == (
      f'Cannot import architecture module {module!r} from {name!r}: No '
      f"module named {module.split('.')[0]!r} (run from the folder that "
      f'holds {path}, or add it to PYTHONPATH).')


def test_a_module_whose_own_import_fails_is_told_apart(plugins):
  (plugins / 'inner_fails.py').write_text('import no_such_dependency\n')
  with pytest.raises(ValueError) as err:
    architectures.resolve('inner_fails:Net')
  text = str(err.value)
  assert text.startswith("Cannot import architecture module 'inner_fails' "
                         "from 'inner_fails:Net': the module (")
  assert str(plugins / 'inner_fails.py') in text
  assert text.endswith('was found, but an import inside it failed: '
                       "ModuleNotFoundError: No module named "
                       "'no_such_dependency'.")
  assert 'PYTHONPATH' not in text


@pytest.mark.parametrize('name', ['plugins:', ':DeepSets', 'plugins:A.B',
                                  'plu-gins:DeepSets'])
def test_a_malformed_import_path_is_refused(name):
  with pytest.raises(ValueError, match=f'{name!r} is not an import path: '
                     "give module:Attribute, e.g. 'my_pkg.my_module:"
                     "MyArchitecture', or one of mlp, smp"):
    PPOConfig(architecture=name)


# -- the pre-start check -------------------------------------------------------


def _experiment(network, methods='ppo'):
  config = _tiny(methods=methods)
  config.ppo.architecture = network
  return experiment.build(config), config


def test_the_pre_start_check_runs_each_agents_networks(plugins):
  _, config = _experiment('plugins:Bad', 'ppo,ppo@mlp')
  with pytest.raises(ValueError) as err:
    sweep.run(config, str(plugins / 'w'))
  assert str(err.value) == (
      'ppo@plugins:Bad on reacher3/g: the network plugins:Bad breaks the '
      'architecture contract (agents/architectures.py): the actor gave '
      '[2, 4, 48] for [2, 4, 11] observations, want [2, 4, 3].')
  assert not (plugins / 'w').exists()


def test_a_network_that_fails_while_built_is_named_as_the_network(plugins):
  del plugins
  exp, config = _experiment('plugins:Breaks')
  with pytest.raises(ValueError) as err:
    experiment.check_agents(exp, config.to_dict())
  assert str(err.value) == (
      'ppo@plugins:Breaks on reacher3/g: the network plugins:Breaks breaks '
      'the architecture contract (agents/architectures.py): building it '
      'raised RuntimeError: no layers for actor')


def test_agents_with_other_internals_and_right_networks_pass(plugins):
  del plugins
  exp, config = _experiment('plugins:DeepSets', 'ppo,plugins:make_agent')
  experiment.check_agents(exp, config.to_dict())


def test_the_launcher_refuses_a_bad_network_in_one_line(tmp_path):
  """The issue's trial: a plug-in from the user's folder, the wrong output
  shape: one line, exit 1, no workdir."""
  (tmp_path / 'mynet.py').write_text(PLUGINS)
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/quickstart.py',
       '--config.ppo.architecture=mynet:Bad', '--config.num_seeds=2',
       '--config.episodes=4', '--workdir=w'], capture_output=True, text=True,
      cwd=tmp_path, check=False,
      env=dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=f'{tmp_path}:{ROOT}'))
  assert proc.returncode == 1
  assert proc.stderr.splitlines() == [
      'error: ppo@mynet:Bad on reacher3/g: the network mynet:Bad breaks the '
      'architecture contract (agents/architectures.py): the actor gave '
      '[2, 4, 48] for [2, 4, 11] observations, want [2, 4, 3].']
  assert not (tmp_path / 'w').exists()
