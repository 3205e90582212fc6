"""Plug-in agents: the README's examples, run as written, and the contract
of what the launcher hands an agent (sources and options by signature)."""

import importlib
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import agents
import hetero_suite
from agents import loop
from agents.sources import SourceModel
from launch.sweep import experiment
from launch.scoring import compare
from launch.sweep import jobs
from launch.scoring import stats
from launch.sweep import driver as sweep
from tests.test_launch import ROOT, _report, _tiny
from tests.test_readme import markdown_modules

TINY = ['--config.num_seeds=2', '--config.episodes=6',
        '--config.ppo.rollout_length=16',
        '--config.ppo.update_epochs=1', '--config.ppo.num_envs=2']


def readme_modules():
  """{file name: code} of the Python blocks that are modules (their
  docstring opens with the file name, e.g. `\"\"\"my_agent.py: ...`),
  wherever they live: README.md and docs/*.md together."""
  return markdown_modules()


def test_readme_agent_runs_through_the_loop(tmp_path, monkeypatch):
  (tmp_path / 'my_agent.py').write_text(readme_modules()['my_agent.py'])
  monkeypatch.syspath_prepend(str(tmp_path))
  seeds = [0, 1]
  venv = hetero_suite.VectorEnv.for_seeds('reacher2', 'g', seeds, 2)
  info = agents.TaskInfo('reacher2/g', venv.state_spec.names,
                         venv.action_spec.names)
  agent = agents.make('my_agent:RandomAgent', info, seeds)
  log = loop.train(agent, venv, num_seeds=2, episodes=3)
  assert log.returns.shape == (2, 3) and np.isfinite(log.returns).all()
  agent.save(str(tmp_path / 'ckpt.json'))
  agent.restore(str(tmp_path / 'ckpt.json'))
  sys.modules.pop('my_agent', None)


def _launch(tmp_path, *args):
  return subprocess.run(
      [sys.executable, '-m', 'launch.run', *args], capture_output=True,
      text=True, cwd=tmp_path, check=False,
      env=dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=f'{tmp_path}:{ROOT}'))


def test_readme_transfer_agent_through_the_launcher(tmp_path):
  modules = readme_modules()
  for name in ('kickstart.py', 'kick_config.py'):
    (tmp_path / name).write_text(modules[name])
  # The README's command, on a small budget, from the user's own folder.
  proc = _launch(tmp_path, '--config=kick_config.py', '--config.agent.beta=2.0',
                 *TINY)
  assert proc.returncode == 0, proc.stderr[-3000:]
  workdir = tmp_path / 'workdir' / 'kickstart'
  results = _report(str(workdir))['results']
  assert {r['method'] for r in results} == {'kickstart:Kickstart'}
  for r in results:  # Its selection shares, as APGT's.
    assert sorted(r['selection']) == [f'reacher2/G{k}' for k in range(1, 5)]
    shares = np.array(list(r['selection'].values()))
    assert set(np.round(shares.sum(0), 2)) <= {0.0, 1.0} and shares.sum()
  with open(workdir / 'config.json') as f:
    stored = json.load(f)
  assert stored['agent'] == {'beta': 2.0, 'decay_updates': 10}
  assert len(stored['source_sha256']) == 4
  # Its own keys are part of the workdir's identity.
  proc = _launch(tmp_path, '--config=kick_config.py', '--config.agent.beta=1.0',
                 *TINY)
  assert proc.returncode != 0 and 'differs in: agent' in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  # Judged against the shipped reference, named without a path from the
  # user's own folder: another budget is refused, naming the command that
  # makes a like-for-like comparison...
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.report', 'workdir/kickstart',
       'ref:reacher3'], capture_output=True, text=True, cwd=tmp_path,
      check=False)
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert 'episode budget 6 vs 1000' in proc.stderr
  # PPO first: the refusal names the comparison that matters.
  assert re.search(r'cannot compare kickstart:Kickstart \[[^]]+\] with ppo '
                   r'\[[^]]+\] on', proc.stderr), proc.stderr
  train, report = re.search(r'run: (.*), then (python -m launch\.report .*)$',
                            proc.stderr.strip()).groups()
  # Its own method beside PPO, into its own workdir, with the runs a
  # verdict takes (it had 2).
  assert '--config.methods=kickstart:Kickstart,ppo' in train
  assert '--config.num_seeds=5' in train and 'PYTHONPATH=' in train
  assert '--workdir=workdir/kickstart' in train.split()
  assert report == 'python -m launch.report workdir/kickstart'
  # ... and the commands it names give verdicts, followed as written.
  path = os.path.dirname(sys.executable) + os.pathsep + os.environ['PATH']
  for command in (train, report):
    proc = subprocess.run(command, shell=True, capture_output=True,
                          text=True, cwd=tmp_path, check=False,
                          env=dict(os.environ, PATH=path))
    assert proc.returncode == 0, proc.stderr[-3000:]
  data = _report(str(workdir))
  # The first two kickstart runs were kept (5 runs, 3 of them new).
  assert {(r['method'], r['num_seeds']) for r in data['results']} == {
      ('kickstart:Kickstart', 5), ('ppo', 5)}
  rows = data['verdicts']
  assert {(v['target'], v['method'], v['reference']) for v in rows} == {
      (t, 'kickstart:Kickstart', 'ppo')
      for t in ('reacher3/g', 'reacher3/g_prime')}
  for v in rows:
    assert v['ci95'][0] <= v['difference'] <= v['ci95'][1]
    assert v['verdict'] in ('better', 'worse', 'no difference at 5 vs 5 runs')
  text = (workdir / 'report.md').read_text()
  assert '## Verdict (success in the 100% phase)' in text


# -- the contract -------------------------------------------------------------

CALLS = []


def plain_factory(task, seeds, config=None):
  CALLS.append(('plain', task.task_id))
  return agents.make('ppo', task, seeds, config)


def forwarding_factory(task, seeds, config=None, **kwargs):
  CALLS.append(('forwarding', sorted(kwargs)))
  return agents.make('ppo', task, seeds, config)


def transfer_factory(task, seeds, config=None, sources=(), options=None):
  CALLS.append(('transfer', [s.source_id for s in sources], options))
  assert all(isinstance(s, SourceModel) for s in sources)
  assert sources[0].state_names == tuple(
      n for n in task.state_names if n not in ('joint_cos/2', 'joint_sin/2'))
  return agents.make('ppo', task, seeds, config)


def test_sources_and_options_are_passed_by_signature():
  info = experiment.task_info('reacher3/g')
  config = dict(_tiny().to_dict())
  exp = experiment.build(_tiny())

  def job(method):
    return exp.job('reacher3/g', method, (0,))
  # The factories as the launcher imports them (pytest may have imported
  # this file under another module name).
  calls = importlib.import_module('tests.test_plugin').CALLS
  calls.clear()
  jobs.make_agent(job('tests.test_plugin:plain_factory'), config, info)
  # **kwargs is no promise to take sources or options: none are passed.
  jobs.make_agent(job('tests.test_plugin:forwarding_factory'), config,
                  info)
  config['agent'] = {'beta': 0.5}
  jobs.make_agent(job('tests.test_plugin:transfer_factory'), config,
                  info)
  assert calls == [('plain', 'reacher3/g'), ('forwarding', []),
                   ('transfer', [f'reacher2/G{k}' for k in range(1, 5)],
                    {'beta': 0.5})]
  # Options for an agent that takes none: an error, not silently dropped.
  with pytest.raises(ValueError, match=r"takes no options.*\['beta'\]"):
    jobs.make_agent(job('tests.test_plugin:plain_factory'), config, info)
  # A source model for another target is refused by the paper's agents.
  other = experiment.task_info('reacher4/g')
  model = SourceModel('reacher2/G1', os.path.join(
      ROOT, 'baselines', 'sources', 'reacher2_G1.pt'), other.state_names,
      other.action_names)
  with pytest.raises(ValueError, match='other dims than reacher3/g'):
    agents.make('apgt', info, (0,), None, sources=[model])


def test_bad_plugin_option_leaves_no_workdir(tmp_path):
  config = _tiny(methods='tests.test_plugin:plain_factory')
  config.unlock()
  config.agent = {'beta': 1.0}
  workdir = tmp_path / 'wd'
  with pytest.raises(ValueError, match='plain_factory on reacher3/g: .*takes '
                     'no options'):
    sweep.run(config, str(workdir))
  assert not workdir.exists()


# -- the verdict's statistics ----------------------------------------------------


def test_iqm_difference_hand_worked():
  # IQM of 4 runs: the mean of the middle two. [0, .2, .4, 1] -> 0.3;
  # [.1, .1, .1, .1] -> 0.1; the difference 0.2.
  diff, lo, hi = stats.iqm_difference([0.0, 0.2, 0.4, 1.0], [0.1] * 4)
  assert diff == pytest.approx(0.2)
  assert lo <= diff <= hi
  # Every resample of constant runs has the same IQMs: the interval is the
  # point, and it excludes 0.
  assert stats.iqm_difference([1.0] * 5, [0.0] * 5) == (1.0, 1.0, 1.0)
  assert stats.verdict(1.0, 1.0, 5, 5) == 'better'
  assert stats.verdict(-0.3, -0.1, 5, 5) == 'worse'
  assert stats.verdict(0.1, 0.1, 1, 1).startswith('too few runs')
  assert stats.verdict(-0.1, 0.2, 20, 20) == 'no difference at 20 vs 20 runs'
  # Resampling is within each method: 8 runs of 0/1 against 8 runs of 0.5
  # give an interval around the 0 difference.
  diff, lo, hi = stats.iqm_difference([0.0, 1.0] * 4, [0.5] * 8)
  assert diff == 0.0 and lo < 0 < hi


def test_verdicts_of_report_entries():
  def entry(label, method, per_run, episodes=10):
    return {'target': 't/g', 'method': f'{method} [{label}]', 'label': label,
            'episodes': episodes, 'time_limit': 2.0,
            'final_success': {'per_run': per_run}}
  entries = [entry('a', 'x', [1.0] * 5), entry('b', 'ppo', [0.0] * 5),
             entry('b', 'apgt', [1.0] * 5), entry('b', 'ptf', [1.0] * 4)]
  # Like for like: x has no like in b but PPO.
  assert [v['reference'] for v in compare.verdicts(entries, 'a', {'b'})] == [
      'ppo [b]']
  rows = compare.verdicts(entries, 'a', {'b'}, all_pairs=True)
  assert [(v['reference'], v['difference'], v['verdict']) for v in rows] == [
      ('ppo [b]', 1.0, 'better'),
      ('apgt [b]', 0.0, 'no difference at 5 vs 5 runs'),
      ('ptf [b]', 0.0, 'too few runs for a verdict (5 vs 4; need 5)')]
  # An earlier phase: the per-run phase scores (here 0 vs 1 in phase 1).
  early = [dict(entry('a', 'x', [1.0] * 5),
                phases={'success_per_run': [[0.0] * 5] * 5}),
           dict(entry('b', 'ppo', [0.0] * 5),
                phases={'success_per_run': [[1.0] * 5] * 5})]
  (row,) = compare.verdicts(early, 'a', {'b'}, phase=0)
  assert (row['phase'], row['difference'], row['verdict']) == (20, -1.0,
                                                               'worse')
  with pytest.raises(ValueError, match='share no target'):
    compare.verdicts([entry('a', 'x', [1.0] * 5),
                     dict(entry('b', 'y', [1.0] * 5), target='u/g')],
                    'a', {'b'})
  with pytest.raises(ValueError, match='episode budget 10 vs 20'):
    compare.verdicts([entry('a', 'x', [1.0]), entry('b', 'ppo', [1.0], 20)],
                    'a', {'b'})
  with pytest.raises(ValueError, match='no method of a has its like in b'):
    compare.verdicts([entry('a', 'x', [1.0]), entry('b', 'y', [1.0])],
                    'a', {'b'})


def test_a_misspelt_plugin_attribute_gets_did_you_mean():
  from agents import core  # pylint: disable=import-outside-toplevel
  # A case slip: the module's own callable, by its right name.
  with pytest.raises(ValueError, match=r"'agents\.ppo:Ppo' does not name a "
                     r'callable agent factory; did you mean agents\.ppo:PPO\?'):
    core.resolve('agents.ppo:Ppo')
  # Nothing near: what the module has.
  with pytest.raises(ValueError, match='; agents.ppo has '):
    core.resolve('agents.ppo:Zzzzzz')


OPTIONS_PLUGIN = '''\
"""A plug-in whose options a dataclass declares."""
import dataclasses

from agents import core
from agents.ppo import PPO


@dataclasses.dataclass(frozen=True)
class CoefOptions:
  coef: float = 0.1
  steps: int = 3


class Coef(PPO):

  def __init__(self, task, seeds, config=None, options: CoefOptions = None):
    super().__init__(task, seeds, config)
    self.options = core.options_from(CoefOptions, options)


class Defaults(PPO):

  @staticmethod
  def default_config():
    return {'weight': 1.0, 'greedy': False}

  def __init__(self, task, seeds, config=None, options=None):
    super().__init__(task, seeds, config)
'''


def test_declared_options_come_from_default_config_or_the_options_dataclass(
    tmp_path, monkeypatch):
  (tmp_path / 'opt_plugins.py').write_text(OPTIONS_PLUGIN)
  monkeypatch.syspath_prepend(str(tmp_path))
  module = importlib.import_module('opt_plugins')
  assert agents.core.declared_options(module.Coef) == {'coef': 0.1,
                                                       'steps': 3}
  assert agents.core.declared_options(module.Defaults) == {'weight': 1.0,
                                                           'greedy': False}
  assert agents.core.declared_options(agents.ppo.PPO) == {}


def test_a_plugins_declared_option_is_set_from_the_command_line(tmp_path):
  (tmp_path / 'opt_plugins.py').write_text(OPTIONS_PLUGIN)
  env = dict(os.environ, MUJOCO_GL='egl',
             PYTHONPATH=f'{tmp_path}{os.pathsep}{ROOT}')

  def run(*flags):
    return subprocess.run(
        [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
         '--config.targets=reacher3/g', '--config.num_seeds=1',
         '--config.episodes=3', '--config.ppo.rollout_length=16',
         '--config.ppo.num_envs=2', '--config.methods=opt_plugins:Coef',
         f'--workdir={tmp_path / "wd"}', *flags], cwd=str(tmp_path),
        env=env, capture_output=True, text=True, check=False)
  proc = run('--config.agent.coeff=0.3', '--config.agent.steps=many')
  assert proc.returncode == 1 and 'Traceback' not in proc.stderr
  assert proc.stderr.strip().splitlines()[-1] == (
      'error: unknown config key agent.coeff; did you mean agent.coef?')
  proc = run('--config.agent.xyz=1')
  assert proc.stderr.strip().splitlines()[-1] == (
      'error: unknown config key agent.xyz (opt_plugins:Coef declares coef, '
      'steps)')
  assert not (tmp_path / 'wd').exists()
  proc = run('--config.agent.steps=many')
  assert proc.stderr.strip().splitlines()[-1] == (
      'error: bad config override agent.steps=many: expected an int, like '
      'the default 3')
  proc = run('--config.agent.coef=0.3')
  assert proc.returncode == 0, proc.stderr[-2000:]
  config = json.loads((tmp_path / 'wd' / 'config.json').read_text())
  assert config['agent'] == {'coef': 0.3}
  assert '--config.agent.coef=0.3' in config['command']
