"""Bad input gets a ValueError naming the offending value and the choices;
on the command line, one line, a non-zero exit and no traceback, from any
folder."""

import os
import subprocess
import sys

import numpy as np
import pytest

import hetero_suite
from launch.sweep import methods
from tests.test_launch import ROOT


@pytest.mark.parametrize('name', ['reacher0', 'reacher-3', 'nope4', 'reacher',
                                  'insert11', 'reacher02', 'Reacher2', '', 3])
def test_bad_domain_names(name):
  with pytest.raises(ValueError, match='valid domains') as err:
    hetero_suite.load(name, 'g')
  assert repr(name) in str(err.value)


def test_bad_task_name_lists_valid_tasks():
  with pytest.raises(ValueError, match="'G5'.*G1, G2, G3, G4, g, g_prime"):
    hetero_suite.load('reacher2', 'G5')


def test_any_n_and_goal_builds_even_if_not_listed():
  assert ('reacher1', 'random') not in hetero_suite.ALL_TASKS
  env = hetero_suite.load('reacher1', 'random', task_kwargs={'random': 0})
  env.reset()
  env.step(np.zeros(1))


@pytest.mark.parametrize('action', [np.zeros(3), np.zeros((2, 2)), 0.0,
                                    np.zeros(5)])
def test_wrong_action_shape(action):
  env = hetero_suite.load('insert4', 'g')
  env.reset()
  with pytest.raises(ValueError, match=r'shape \(4,\)'):
    env.step(action)


@pytest.mark.parametrize('bad', [np.nan, np.inf, -np.inf])
def test_non_finite_action(bad):
  env = hetero_suite.load('reacher3', 'g')
  env.reset()
  with pytest.raises(ValueError, match='finite'):
    env.step(np.array([0.0, bad, 0.0]))


def test_load_domain_slash_task_shorthand():
  env = hetero_suite.load('insert4/g', task_kwargs={'random': 0})
  reference = hetero_suite.load('insert4', 'g', task_kwargs={'random': 0})
  assert env.observation_spec() == reference.observation_spec()
  assert env.action_spec() == reference.action_spec()
  observation, expected = env.reset().observation, reference.reset().observation
  assert observation.keys() == expected.keys()
  for key in expected:
    np.testing.assert_array_equal(observation[key], expected[key])


def test_load_without_task_says_what_to_give():
  with pytest.raises(ValueError, match='task') as err:
    hetero_suite.load('insert4')
  message = str(err.value)
  assert "load('insert4', 'g')" in message and "load('insert4/g')" in message
  assert 'valid tasks: G1, G2, G3, G4, g, g_prime, random' in message


def test_load_shorthand_and_task_name_both_given():
  with pytest.raises(ValueError, match="give one, e.g. load"):
    hetero_suite.load('insert4/g', 'g')


def test_load_shorthand_bad_parts():
  with pytest.raises(ValueError, match="'nope4'.*valid domains"):
    hetero_suite.load('nope4/g')
  with pytest.raises(ValueError, match="'G9'.*valid tasks"):
    hetero_suite.load('reacher2/G9')


def test_task_kwargs_typo_lists_valid_keys():
  with pytest.raises(ValueError, match="'time_limt'") as err:
    hetero_suite.load('insert4', 'g', task_kwargs={'time_limt': 5})
  assert 'valid keys: include_velocity, random, time_limit' in str(err.value)
  with pytest.raises(ValueError, match='number of links is in the domain'):
    hetero_suite.load('insert4', 'g', task_kwargs={'n_links': 3})
  with pytest.raises(ValueError, match='must be a dict'):
    hetero_suite.load('insert4', 'g', task_kwargs=['time_limit'])


def test_environment_kwargs_typo_lists_valid_keys():
  with pytest.raises(ValueError, match="'flat_obs'.*control_timestep") as err:
    hetero_suite.load('reacher2', 'g', environment_kwargs={'flat_obs': True})
  assert 'time_limit' not in str(err.value)
  with pytest.raises(ValueError, match='time_limit goes in task_kwargs'):
    hetero_suite.load('reacher2', 'g', environment_kwargs={'time_limit': 1})
  env = hetero_suite.load('reacher2/g', task_kwargs={'time_limit': 1},
                          environment_kwargs={'flat_observation': True})
  assert list(env.observation_spec()) == ['observations']


@pytest.mark.parametrize('name, suggestion', [
    ('apgt_a05', 'apgt_a0.5'), ('apgt_a025', 'apgt_a0.25'),
    ('apgt_a075', 'apgt_a0.75'), ('apgt_a2', 'apgt_a0.2'),
    ('apgt_a01', 'apgt_a0.1'),  # Read as 1 it would be valid: still a typo.
    ('kickstrat', 'kickstart'), ('PPO', 'ppo'), ('APGT_A0.5', 'apgt_a0.5'),
    ('finetun', 'finetune'), ('ptff', 'ptf')])
def test_a_method_typo_is_never_read_as_a_value(name, suggestion):
  with pytest.raises(ValueError) as err:
    methods.parse(name)
  message = str(err.value)
  assert message.startswith(f'Unknown method {name!r}; did you mean '
                            f'{suggestion}')
  assert '\n' not in message and len(message) < 120, message
  assert 'registered agents' not in message  # No list beside a suggestion.


def test_an_unknown_method_without_a_close_name_lists_the_valid_ones():
  with pytest.raises(ValueError) as err:
    methods.parse('zzzz')
  message = str(err.value)
  assert message.startswith("Unknown method 'zzzz'; valid: ppo, apgt_a<alpha>")
  assert 'kickstart' in message and 'import path' in message
  # The modular family as one pattern, not six names.
  assert ('{ppo,modular_zeroshot,modular_finetune,modular_critic}_'
          '{smp,transformer}') in message
  assert 'METHOD@NETWORK' in message
  assert '\n' not in message and len(message) < 280, message


def test_valid_method_names_and_a_dotted_alpha_out_of_range():
  assert methods.parse('apgt_a0.5').kwargs == {'alpha': 0.5}
  assert methods.parse('apgt_a0').kwargs == {'alpha': 0.0}
  assert methods.parse('apgt_a1').kwargs == {'alpha': 1.0}
  # Written with its dot, 1.5 is the value meant: it is out of range.
  with pytest.raises(ValueError, match=r"'apgt_a1.5': alpha must be in"):
    methods.parse('apgt_a1.5')


def _cli(module, *args, cwd):
  """A launch CLI run from `cwd`, a folder outside the repository."""
  return subprocess.run([sys.executable, '-m', module, *args],
                        capture_output=True, text=True, cwd=cwd, check=False,
                        env=dict(os.environ, MUJOCO_GL='egl',
                                 PYTHONPATH=ROOT))


def _one_line_error(proc):
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  lines = proc.stderr.strip().splitlines()
  assert len(lines) == 1 and lines[0].startswith('error: '), proc.stderr
  return lines[0]


# A plugin's config whose agent section has keys (the shipped ones' is empty).
_AGENT_CONFIG = """
from configs import reacher3


def get_config():
  config = reacher3.get_config()
  config.agent.beta = 0.5
  return config
"""


@pytest.mark.parametrize('config, key, says, not_says', [
    ('agent_config.py', 'betta', 'did you mean agent.beta?', 'is empty'),
    ('agent_config.py', 'xyz', 'config.agent has beta', 'is empty'),
    ('configs/reacher3.py', 'beta', 'config.agent is empty until your config '
     'file declares its keys', 'did you mean'),
])
def test_an_agent_key_typo_says_empty_only_when_it_is(tmp_path, config, key,
                                                      says, not_says):
  (tmp_path / 'agent_config.py').write_text(_AGENT_CONFIG)
  line = _one_line_error(_cli('launch.run', f'--config={config}',
                              f'--config.agent.{key}=0.2', cwd=tmp_path))
  assert f'unknown config key agent.{key}' in line
  assert says in line and not_says not in line, line


@pytest.mark.parametrize('args', [[], ['--config.num_seeds=1'],
                                  ['--workdir=wd']])
def test_a_missing_config_flag_gives_an_example(tmp_path, args):
  line = _one_line_error(_cli('launch.run', *args, cwd=tmp_path))
  assert line.startswith('error: give --config, e.g. python -m launch.run '
                         '--config=configs/reacher3.py')
  assert all(f' {n},' in line for n in ('insert3', 'insert4', 'reacher3'))
  assert not (tmp_path / 'wd').exists()


@pytest.mark.parametrize('path', ['configs/nope.py', 'configs/nope.py:gae',
                                  'mine.py'])
def test_a_config_file_that_exists_nowhere_is_named(tmp_path, path):
  line = _one_line_error(_cli('launch.run', f'--config={path}', cwd=tmp_path))
  assert f'no config file {path.split(":")[0]} under {tmp_path}' in line
  assert all(f' {n},' in line for n in ('insert3', 'insert4', 'reacher3'))
  assert os.path.join(ROOT, 'configs') in line


@pytest.mark.parametrize('module, args, path', [
    ('launch.input_rules', ['baselines/nope'], 'baselines/nope'),
    ('launch.input_rules', ['rules'], 'rules'),
    ('launch.report', ['baselines/scores/nope.json', '--out=o'],
     'baselines/scores/nope.json'),
    ('launch.claims', ['nope', 'ref:reacher4'], 'nope'),
])
def test_a_data_path_that_exists_nowhere_is_named_as_missing(
    tmp_path, module, args, path):
  line = _one_line_error(_cli(module, *args, cwd=tmp_path))
  assert f': {path} (not under {tmp_path}' in line, line
  assert 'holds none' not in line and 'neither' not in line
  if path.startswith('baselines/'):
    assert f'nor in the shipped {os.path.join(ROOT, "baselines")}' in line
