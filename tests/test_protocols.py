"""Protocols as checked config values, and the paper's tables from reports."""

import os
import subprocess
import sys

import numpy as np
import pytest

from configs import insert4
from configs import protocols
from launch.scoring import compare
from launch.sweep import experiment
from tests.test_launch import ROOT, _cli


def test_paper_protocol_sets_one_step_advantages():
  config = insert4.get_config('paper')
  assert config.protocol == 'paper' and config.ppo.gae_lambda == 0.0
  assert insert4.get_config().protocol == protocols.DEFAULT
  experiment.build(config)
  config.ppo.gae_lambda = 0.9
  with pytest.raises(ValueError, match=r"protocol 'paper' sets "
                     r'ppo.gae_lambda = 0.0, but the config has 0.9'):
    experiment.build(config)
  config.protocol = 'custom'
  experiment.build(config)
  with pytest.raises(ValueError, match="Unknown protocol 'nope'"):
    insert4.get_config('nope')


def test_protocol_errors_are_one_line(tmp_path):
  for args, message in (
      (['--config=configs/reacher3.py:nope'], "Unknown protocol 'nope'"),
      (['--config=configs/reacher3.py:paper', '--config.ppo.gae_lambda=0.5'],
       'protocol=custom')):
    proc = _cli(*args, f'--workdir={tmp_path / "wd"}')
    assert proc.returncode != 0 and 'Traceback' not in proc.stderr
    assert message in proc.stderr
    assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert not (tmp_path / 'wd').exists()


def _entry(target, method, success, reward):
  return {'target': target, 'method': method,
          'phases': {'success': success, 'reward': reward}}


def test_paper_table_averages_the_four_tasks_as_the_paper():
  targets = ['reacher3/g', 'reacher3/g_prime', 'reacher4/g',
             'reacher4/g_prime']
  results = [_entry(t, 'ppo', [0.1 * k] * 5, [-10.0 * k] * 5)
             for k, t in enumerate(targets, 1)]
  # apgt_a0.5 ran on three targets only: not in the table.
  results += [_entry(t, 'apgt_a0.5', [1.0] * 5, [0.0] * 5)
              for t in targets[:3]]
  results.append(_entry('insert4/g', 'ppo', [1.0] * 5, [0.0] * 5))
  rows = compare.paper_table(results, 'III')
  assert list(rows) == ['ppo']
  # (0.1 + 0.2 + 0.3 + 0.4) / 4 = 0.25; the paper's PPO row: .13 .33 .79 .98
  # .99.
  np.testing.assert_allclose(rows['ppo']['success']['ours'], [0.25] * 5)
  np.testing.assert_allclose(rows['ppo']['success']['diff'],
                             [0.12, -0.08, -0.54, -0.73, -0.74], atol=1e-9)
  np.testing.assert_allclose(rows['ppo']['reward']['ours'], [-25.0] * 5)
  with pytest.raises(ValueError, match='Table IV needs every method'):
    compare.paper_table(results, 'IV')
  with pytest.raises(ValueError, match="Unknown paper table 'V'"):
    compare.paper_table(results, 'V')


def test_paper_table_cli_from_reference_scores(tmp_path):
  scores = os.path.join(ROOT, 'baselines', 'scores')
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.report', '--paper_table=IV',
       os.path.join(scores, 'insert3.json'),
       os.path.join(scores, 'insert4.json'), f'--out={tmp_path}'],
      capture_output=True, text=True, cwd=ROOT, check=False)
  assert proc.returncode == 0, proc.stderr[-2000:]
  text = (tmp_path / 'paper_table_IV.md').read_text()
  # The paper's PPO cell at 100% success: 0.71.
  assert '| ppo |' in text and '(0.71, ' in text
  assert len([line for line in text.splitlines() if line.startswith(
      '| ') and '(' in line]) == 6  # The paper's six methods.


def test_every_protocol_transfers_from_the_chosen_set_by_default():
  import baselines  # pylint: disable=import-outside-toplevel
  # The criterion of configs/base.py picks the GAE-trained set for every
  # protocol; the paper protocol's own set stays selectable.
  for protocol, sub in (('gae', ''), ('paper', 'paper')):
    assert baselines.source_path('reacher2/G1', '', protocol) == os.path.join(
        baselines.SOURCES_DIR, 'reacher2_G1.pt')
    trained = os.path.join(baselines.shipped_sources_dir(protocol),
                           'reacher2_G1.pt')
    assert trained == os.path.join(baselines.SOURCES_DIR, sub,
                                   'reacher2_G1.pt')
    assert os.path.exists(trained)
  config = insert4.get_config('paper')
  assert experiment.build(config).source_path('reacher2/G4') == (
      os.path.join(baselines.SOURCES_DIR, 'reacher2_G4.pt'))
  config.sources_dir = baselines.shipped_sources_dir('paper')
  assert experiment.build(config).source_path('reacher2/G4').endswith(
      os.path.join('sources', 'paper', 'reacher2_G4.pt'))
