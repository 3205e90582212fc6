"""The leaderboard: ranking, groups, probability of improvement and
profiles on hand-made reports; the CLI on the shipped reference scores
with a user's own workdir as one more row."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from launch import leaderboard
from launch import sweep
from tests.test_launch import ROOT, _tiny

LADDER = ('insert5/g', 'insert5/g_prime', 'insert6/g', 'insert6/g_prime')


def _report(path, finals, experiment='ladder', targets=LADDER):
  """A report.json where method m's runs end with success finals[m]."""
  results = []
  for target in targets:
    for method, runs in finals.items():
      per_run = [[r] * 5 for r in runs]
      results.append({'target': target, 'method': method, 'protocol': 'paper',
                      'num_seeds': len(runs), 'episodes': 600,
                      'phases': {'success_per_run': per_run},
                      'final_success': {'per_run': list(runs)}})
  path.write_text(json.dumps({'experiment': experiment, 'results': results}))
  return str(path)


def test_ranks_groups_and_improvement(tmp_path):
  path = _report(tmp_path / 'r.json', {
      'best': [0.9, 0.8, 0.9, 0.85, 0.9], 'good': [0.85, 0.9, 0.8, 0.9, 0.8],
      'low': [0.1, 0.2, 0.1, 0.15, 0.1], 'half': [0.4, 0.5, 0.5, 0.6, 0.5]})
  (board,) = leaderboard.build([path])
  assert board['tier'] == 'ladder' and board['protocol'] == 'paper'
  assert [r['method'] for r in board['rows']] == ['best', 'good', 'half',
                                                  'low']
  # best and good overlap; half and low lie apart from them and each other.
  assert [r['group'] for r in board['rows']] == [1, 1, 2, 3]
  assert board['groups'] == 3
  # IQM of [0.8, 0.85, 0.9, 0.9, 0.9] (trimmed 25% each side) on every task.
  assert board['rows'][0]['final'][0] == pytest.approx(
      np.mean([0.85, 0.9, 0.9]))
  p = board['improvement']
  assert p['best']['low'] == [1.0, 1.0, 1.0]
  for x in p:
    for y in p[x]:
      assert p[x][y][0] + p[y][x][0] == pytest.approx(1.0)
  # Profiles: every run of `low` is below 0.25.
  taus = np.asarray(board['thresholds'])
  assert np.asarray(board['profiles']['low'])[taus >= 0.25].max() == 0.0


def test_incomplete_methods_are_listed_not_ranked(tmp_path):
  full = _report(tmp_path / 'a.json', {'ppo': [0.5] * 5})
  part = _report(tmp_path / 'b.json', {'mine': [0.9] * 5},
                 targets=LADDER[:2])
  (board,) = leaderboard.build([full, part])
  assert [r['method'] for r in board['rows']] == ['ppo']
  assert board['incomplete'] == {'mine': list(LADDER[:2])}
  assert 'mine (on 2 of 4 targets: not ranked)' in leaderboard.markdown(
      [board])


def test_cli_ranks_the_references_and_a_users_workdir(tmp_path):
  workdir = str(tmp_path / 'mine')
  config = _tiny(targets=','.join(leaderboard.paper_targets()),
                 num_seeds=1)
  sweep.run(config, workdir)
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.leaderboard', '--references', workdir,
       f'--out={tmp_path}'], capture_output=True, text=True, cwd=tmp_path,
      check=False, env=dict(os.environ, MUJOCO_GL='egl'))
  assert proc.returncode == 0, proc.stderr[-2000:]
  data = json.loads((tmp_path / 'leaderboard.json').read_text())
  tiers = {b['tier']: b for b in data['boards']}
  assert set(tiers) == {'paper', 'ladder'}
  paper = [r['method'] for r in tiers['paper']['rows']]
  assert 'ppo [mine]' in paper and 'apgt_a0.5' in paper
  assert (tmp_path / 'leaderboard.png').exists()
  assert '## ladder tier, paper protocol' in (
      tmp_path / 'leaderboard.md').read_text()
  proc = subprocess.run([sys.executable, '-m', 'launch.leaderboard'],
                        capture_output=True, text=True, cwd=ROOT, check=False)
  assert proc.returncode != 0 and proc.stderr.strip().count('\n') == 0
