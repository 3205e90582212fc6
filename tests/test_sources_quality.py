"""Source quality: the `centre` source-input rule, the math of
`launch.sources_quality` by hand-worked numbers, and its CLI."""

import hashlib
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import agents
import baselines
import hetero_suite
from agents.apgt.agent import APGTOptions
from agents.ppo import PPO
from agents.ptf.agent import PTFOptions
from agents.sources import CONSTANT_INPUTS
from agents.sources import SourceModel
from launch import sources_quality as sq
from launch.scoring import critic_fit

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _names(domain, task):
  env = hetero_suite.load(domain, task)
  return (hetero_suite.state_spec(env).names,
          hetero_suite.action_spec(env).names)


def _target_obs(names, **values):
  obs = np.zeros(len(names))
  for name, value in values.items():
    obs[names.index(name.replace('__', '/'))] = value
  return obs[None]


# -- the 'centre' rule -----------------------------------------------------

def _fake_source(tmp_path):
  """A reacher2/G1 source whose normaliser is set by hand."""
  names, actions = _names('reacher2', 'G1')
  agent = PPO(agents.TaskInfo('reacher2/G1', names, actions), [0])
  stats = {'joint_cos/0': (0.5, 0.25), 'to_goal/x': (0.0, 0.01),
           'to_goal/y': (0.0, 0.01),
           # Never varied: the fixed goal (0.19, 0) and the planar z.
           'goal/x': (0.19, 2e-9), 'goal/y': (0.0, 2e-9),
           'to_goal/z': (0.0, 2e-9)}
  for name, (mean, var) in stats.items():
    agent.obs_norm.mean[0, names.index(name)] = mean
    agent.obs_norm.var[0, names.index(name)] = var
  path = str(tmp_path / 'reacher2_G1.pt')
  agent.save(path)
  return path


def test_centre_against_hand_worked_numbers(tmp_path):
  names, actions = _names('reacher3', 'g_prime')
  source = SourceModel('reacher2/G1', _fake_source(tmp_path), names, actions)
  src = source.state_names
  constant = [src.index(n) for n in ('goal/x', 'goal/y', 'to_goal/z')]
  varying = [src.index(n) for n in ('joint_cos/0', 'to_goal/x',
                                    'to_goal/y')]
  assert [src[i] for i in np.flatnonzero(source.constant_dims)] == [
      'goal/x', 'goal/y', 'to_goal/z']
  # g' is at (0.134, -0.134); to_goal/y = 2 is 20 stds out: clipped.
  obs = _target_obs(names, goal__x=0.134, goal__y=-0.134, to_goal__z=0.0,
                    joint_cos__0=1.0, to_goal__x=0.5, to_goal__y=2.0)
  # pylint: disable=protected-access
  z = {rule: source.with_constant_inputs(rule)._inputs(obs)[0][0, 0].numpy()
       for rule in CONSTANT_INPUTS}
  # pylint: enable=protected-access
  # clip: (0.134 - 0.19) / sqrt(2e-9 + 1e-8) = -511 and -0.134 / 1.1e-4 =
  # -1223, both at the -10 clip; to_goal/z at its mean: 0.
  np.testing.assert_allclose(z['clip'][constant], [-10, -10, 0])
  np.testing.assert_allclose(z['mean'][constant], [0, 0, 0])
  # centre: minus the mean, in metres, unscaled and unclipped.
  np.testing.assert_allclose(z['centre'][constant], [-0.056, -0.134, 0],
                             atol=1e-7)
  # Varying dims, the same under every rule: (1 - 0.5) / sqrt(0.25) = 1,
  # 0.5 / sqrt(0.01) = 5, and 2 / 0.1 = 20 clipped to 10.
  for rule in CONSTANT_INPUTS:
    np.testing.assert_allclose(z[rule][varying], [1, 5, 10], rtol=1e-6)
  values = {rule: source.with_constant_inputs(rule).value(obs)[0]
            for rule in CONSTANT_INPUTS}
  assert np.isfinite(list(values.values())).all()
  assert values['centre'] != values['clip']


def test_centre_on_a_shipped_source():
  names, actions = _names('reacher3', 'g_prime')
  source = SourceModel('reacher2/G1', baselines.source_path('reacher2/G1'),
                       names, actions).with_constant_inputs('centre')
  obs = _target_obs(names, goal__x=0.19 * np.cos(np.pi / 4),
                    goal__y=-0.19 * np.sin(np.pi / 4))
  z = source._inputs(obs)[0][0, 0].numpy()  # pylint: disable=protected-access
  goal = [source.state_names.index('goal/x'),
          source.state_names.index('goal/y')]
  # Its goal was G1 = (0.19, 0): g' - G1 = (0.1344 - 0.19, -0.1344).
  np.testing.assert_allclose(z[goal], [-0.0556, -0.1344], atol=1e-4)


def test_centre_is_a_valid_option():
  assert CONSTANT_INPUTS == ('clip', 'mean', 'centre')
  assert APGTOptions(source_constants='centre').source_constants == 'centre'
  assert PTFOptions(source_constants='centre').source_constants == 'centre'
  with pytest.raises(ValueError, match="clip, mean, centre, got 'center'"):
    APGTOptions(source_constants='center')


# -- the math ---------------------------------------------------------------

def test_returns_to_go_hand_worked():
  nan = np.nan
  # Env 0: an episode terminated at t=2, one truncated at t=4 (V(final) =
  # 10), one not ended by T. Env 1: a one-step episode terminated at t=0,
  # a one-step truncated at t=1 (V(final) = -4), then unended.
  rewards = np.array([[1, 2], [1, 0], [1, 1], [1, 1], [1, 1], [1, 1]], float)
  terminated = np.zeros((6, 2), bool)
  truncated = np.zeros((6, 2), bool)
  terminated[2, 0] = terminated[0, 1] = True
  truncated[4, 0] = truncated[1, 1] = True
  final_values = np.full((6, 2), nan)  # Read only where truncated.
  final_values[4, 0], final_values[1, 1] = 10.0, -4.0
  g = critic_fit.returns_to_go(rewards, terminated, truncated, final_values, 0.5)
  # G2 = 1, G1 = 1 + 0.5 * 1, G0 = 1 + 0.5 * 1.5; G4 = 1 + 0.5 * 10,
  # G3 = 1 + 0.5 * 6; env 1: G0 = 2, G1 = 0 + 0.5 * -4.
  np.testing.assert_array_equal(g[:, 0], [1.75, 1.5, 1.0, 4.0, 6.0, nan])
  np.testing.assert_array_equal(g[:, 1], [2.0, -2.0, nan, nan, nan, nan])


def test_explained_variance_and_rmse():
  returns = [1.0, 2.0, 3.0, 4.0]
  # G - V = (0, 0, 0, -1): Var 0.1875 against Var(G) = 1.25.
  assert critic_fit.explained_variance(returns, [1, 2, 3, 5]) == pytest.approx(0.85)
  assert critic_fit.rmse(returns, [1, 2, 3, 5]) == pytest.approx(0.5)
  # A constant offset: every bit of variance explained, RMSE the offset.
  assert critic_fit.explained_variance(returns, [3, 4, 5, 6]) == pytest.approx(1.0)
  assert critic_fit.rmse(returns, [3, 4, 5, 6]) == pytest.approx(2.0)
  assert critic_fit.explained_variance(returns, [2.5] * 4) == pytest.approx(0.0)
  assert np.isnan(critic_fit.explained_variance([2.0, 2.0], [1.0, 3.0]))


def test_summarise_spearman_and_protocol():
  out = critic_fit.summarise([0.5, np.nan, 0.7])
  assert out == {'spearman_mean': pytest.approx(0.6), 'spearman_min': 0.5,
                 'spearman_max': 0.7, 'runs': 3, 'per_run': [0.5, None, 0.7]}
  assert critic_fit.summarise([np.nan])['spearman_mean'] is None
  assert critic_fit.spearman([1, 2, 3], [10, 30, 20]) == pytest.approx(0.5)
  assert np.isnan(critic_fit.spearman([1, 1, 1], [1, 2, 3]))
  assert sq.protocol_of({'gae_lambda': 0.0}) == 'paper'
  assert sq.protocol_of({'gae_lambda': 0.95}) == 'gae'
  assert sq.protocol_of({'gae_lambda': 0.5}) == 'custom'


def test_source_time_limit():
  assert sq.source_time_limit({}, {'time_limit': 3.0}) == 3.0
  assert sq.source_time_limit(
      {'command': 'x --config.time_limit=1.5 --y'}, {}) == 1.5
  assert sq.source_time_limit({'command': 'x'}, {}) == 2.0  # base.py's.


def test_targets_are_compared_like_for_like():
  config = {'ppo': {'gae_lambda': 0.95}, 'sources': 'reacher2/G1',
            'targets': 'reacher3/g'}
  # A GAE workdir for a paper-protocol source, and one that does not serve
  # it: neither is read.
  assert sq.target_quality('reacher2/G1', 'unused.pt', 'paper',
                           {'/nowhere': config}, {}) == ({}, [])
  assert sq.target_quality('reacher2/G2', 'unused.pt', 'gae',
                           {'/nowhere': config}, {}) == ({}, [])


# -- the CLI ----------------------------------------------------------------

def _cli(module, *args):
  return subprocess.run([sys.executable, '-m', module, *args],
                        capture_output=True, text=True, cwd=ROOT, check=False,
                        env=dict(os.environ, MUJOCO_GL='egl'))


def _sha(path):
  with open(path, 'rb') as f:
    return hashlib.sha256(f.read()).hexdigest()


def test_cli_smoke_into_a_copy(tmp_path):
  shipped = baselines.shipped_sources_dir('paper')
  before = {f: _sha(os.path.join(shipped, f)) for f in os.listdir(shipped)}
  copy = tmp_path / 'set'
  copy.mkdir()
  shutil.copy(os.path.join(shipped, 'reacher2_G1.pt'), copy)
  with open(os.path.join(shipped, 'sources.json')) as f:
    index = json.load(f)
  index['sources'] = [e for e in index['sources']
                      if e['task'] == 'reacher2/G1']
  (copy / 'sources.json').write_text(json.dumps(index))
  workdir = tmp_path / 'target'
  proc = _cli('launch.run', '--config=configs/reacher3.py',
              '--config.targets=reacher3/g_prime',
              '--config.sources=reacher2/G1', '--config.methods=ppo',
              '--config.num_seeds=2', '--config.episodes=4',
              '--config.ppo.rollout_length=16', '--config.ppo.num_envs=2',
              f'--workdir={workdir}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  proc = _cli('launch.sources_quality', str(copy),
              f'--target_workdirs={workdir}', '--episodes=2', '--envs=2',
              '--target_episodes=2', '--eval_episodes=2')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert 'reacher3/g_prime' in proc.stdout
  (entry,) = json.loads((copy / 'sources.json').read_text())['sources']
  kept = {k: v for k, v in index['sources'][0].items() if k != 'quality'}
  assert {k: v for k, v in entry.items() if k != 'quality'} == kept
  assert kept.keys() >= {'task', 'file', 'seed', 'eval_success'}
  quality = entry['quality']
  own = quality['own']
  assert 0 <= own['deterministic_success'] <= 1
  assert own['episodes'] >= 2 and own['states'] > 0
  assert np.isfinite([own['critic_rmse'], own['critic_explained_variance'],
                      own['deterministic_return']]).all()
  assert (own['gamma'], own['time_limit'], own['eval_episodes']) == (
      0.99, 2.0, 2)
  assert quality['protocol'] == 'paper'
  rules = quality['targets']['reacher3/g_prime']
  assert set(rules) == set(CONSTANT_INPUTS)
  for summary in rules.values():
    assert summary['runs'] == 2
    assert -1 <= summary['spearman_min'] <= summary['spearman_mean'] <= (
        summary['spearman_max']) <= 1
  (used,) = quality['target_workdirs']
  assert (used['workdir'], used['protocol'], used['num_seeds'],
          used['episodes']) == (str(workdir), 'paper', 2, 4)
  assert '--episodes=2' in quality['command']
  assert _sha(copy / 'reacher2_G1.pt') == before['reacher2_G1.pt']
  assert {f: _sha(os.path.join(shipped, f))
          for f in os.listdir(shipped)} == before


@pytest.mark.parametrize('args,message', [
    (['/nonexistent/set'], 'no such source set: /nonexistent/set'),
    (['--episodes=0'], '--episodes must be >= 1, got 0'),
    ([baselines.SOURCES_DIR, '--target_workdirs=/nonexistent/wd'],
     'is not a workdir of launch.run'),
])
def test_cli_bad_input_is_one_line(args, message):
  proc = _cli('launch.sources_quality', *args)
  assert proc.returncode != 0
  assert 'Traceback' not in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert message in proc.stderr
