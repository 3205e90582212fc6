"""The report's parts by hand: reference names, labels, right sources, the
like-for-like command, the ETA, PPO first in report.md, and a headless GL
backend picked by default."""

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import baselines
from hetero_suite import goals
from hetero_suite import headless
from launch.scoring import compare
from launch import report as report_cmd
from launch.scoring import report
from launch.scoring import inputs as inputs_lib
from launch.scoring import results
from tests.test_launch import ROOT


def test_reference_names_resolve_under_the_workdir_protocol():
  scores = baselines.SCORES_DIR
  assert inputs_lib.reference_path('reacher3', 'paper') == os.path.join(
      scores, 'paper_protocol', 'reacher3.json')
  assert inputs_lib.reference_path('reacher3', 'gae') == os.path.join(
      scores, 'reacher3.json')
  assert inputs_lib.reference_path('ladder', 'paper') == os.path.join(
      scores, 'ladder.json')
  assert inputs_lib.reference_path('ladder', 'gae') == os.path.join(
      scores, 'ladder_gae.json')
  # A full name wins whatever the protocol; no protocol: the default.
  assert inputs_lib.reference_path('paper_protocol/insert4', 'gae').endswith(
      os.path.join('paper_protocol', 'insert4.json'))
  assert inputs_lib.reference_path('insert4').endswith(
      os.path.join('paper_protocol', 'insert4.json'))
  assert 'paper_protocol/insert4' in inputs_lib.reference_names()
  with pytest.raises(ValueError, match='No reference scores ref:nope; valid: '
                     'ref:insert3, '):
    inputs_lib.reference_path('nope', 'paper')


def test_labels_are_the_shortest_unique_tails():
  assert inputs_lib.labels(['workdir/kickstart/', '/x/scores/paper_protocol/'
                         'reacher3.json']) == ['kickstart', 'reacher3']
  assert inputs_lib.labels(['a/x/run', 'b/x/run']) == ['a/x/run', 'b/x/run']
  assert inputs_lib.labels(['a/x/run', 'b/y/run']) == ['x/run', 'y/run']
  assert inputs_lib.labels(['p', 'q'], ['mine', 'ref']) == ['mine', 'ref']
  with pytest.raises(ValueError, match='distinct labels'):
    inputs_lib.labels(['p', 'q'], ['same', 'same'])
  with pytest.raises(ValueError, match='2 names for 1 inputs'):
    inputs_lib.labels(['p'], ['a', 'b'])


def test_right_sources_are_those_nearest_the_target_goal():
  # g is G1's goal; g' lies halfway between G1 and G4 (Sec. IV-B).
  assert goals.nearest('g', ['G1', 'G2', 'G3', 'G4']) == ('G1',)
  assert goals.nearest('g_prime', ['G1', 'G2', 'G3', 'G4']) == ('G1', 'G4')
  ladder = ['reacher2/G1', 'reacher2/G4', 'insert3/g', 'insert4/g_prime']
  assert results.right_sources('insert5/g', ladder) == ('reacher2/G1',
                                                        'insert3/g')
  assert results.right_sources('insert5/g_prime', ladder) == (
      'insert4/g_prime',)
  assert results.right_sources('reacher3/random', ladder) == ()
  with pytest.raises(ValueError, match="Unknown fixed goal 'G9'"):
    goals.nearest('g', ['G9'])


def test_like_for_like_command_trains_ppo_beside_the_runs():
  command = ("PYTHONPATH=/my/dir python -m launch.run --config=kick.py "
             "--config.episodes=200 --config.methods=kickstart:Kickstart "
             "--config.num_seeds=2 --workdir=w/k")
  # The same workdir (its PPO runs reused), the own method kept, at least
  # the runs a verdict takes, then the workdir's own report.
  assert compare.like_for_like(command, 'w/k/', ['kickstart:Kickstart'],
                               2) == (
      'PYTHONPATH=/my/dir python -m launch.run --config=kick.py '
      '--config.episodes=200 --config.methods=kickstart:Kickstart,ppo '
      '--config.num_seeds=5 --workdir=w/k, then python -m launch.report w/k')
  # More runs than the minimum are kept; PPO is named once.
  assert '--config.num_seeds=8 ' in compare.like_for_like(
      command, 'w/k', ['ppo', 'mine'], 8)
  assert '--config.methods=mine,ppo ' in compare.like_for_like(
      command, 'w/k', ['ppo', 'mine'], 8)
  assert compare.like_for_like(None, 'wd').startswith(
      'python -m launch.run --config=<your config> --config.methods=ppo '
      '--config.num_seeds=5 --workdir=wd')


def _entry(method, per_run, label=None, selection=None):
  return {'target': 'reacher3/g', 'method': method, 'num_seeds': len(per_run),
          'episodes': 100, 'time_limit': 2.0, 'protocol': 'paper',
          'env_steps': 1000, 'label': label, 'selection': selection,
          'phases': {'reward': [0.0] * 5, 'success': [0.5] * 5,
                     'success_per_run': [[v] * 5 for v in per_run]},
          'final_success': {'iqm': 0.5, 'ci95': [0.4, 0.6],
                            'per_run': list(per_run)}}


def test_report_puts_ppo_first_with_every_difference_from_it():
  shares = {'reacher2/G1': [1.0] * 5, 'reacher2/G2': [0.0] * 5}
  rows = [_entry('apgt_a0.5', [1.0] * 6, selection=shares),
          _entry('ptf', [0.0] * 6, selection=shares),
          _entry('ppo', [0.0] * 6)]
  text = report.markdown('reacher3', rows)
  table = [line for line in text.splitlines() if line.startswith('| ')]
  assert table[1].startswith('| ppo |') and '| - |' in table[1]
  # apgt: 1.0 against PPO's 0.0 in every run and resample.
  assert '| +1.00 [+1.00, +1.00] |' in table[2]
  assert 'Source selection of apgt_a0.5' in text
  assert 'Option choices of ptf' in text
  provenance = report.provenance_markdown(
      [dict(rows[0], commits=['abc'], commands=['python -m launch.run'])], [])
  assert (text + provenance).count('\n\n## Provenance') == 1


def test_headless_backend_by_default_and_the_user_wins():
  linux, found = 'linux', lambda lib: f'lib{lib}.so.1'
  assert headless.default_backend({}, linux, found) == 'egl'
  assert headless.default_backend({}, linux, lambda lib: (
      'libOSMesa.so' if lib == 'OSMesa' else None)) == 'osmesa'
  assert headless.default_backend({}, linux, lambda lib: None) is None
  assert headless.default_backend({'MUJOCO_GL': 'osmesa'}, linux,
                                  found) is None
  assert headless.default_backend({'DISPLAY': ':0'}, linux, found) is None
  assert headless.default_backend({}, 'darwin', found) is None


def test_report_entry_point_is_quiet_without_a_display(tmp_path):
  env = {k: v for k, v in os.environ.items()
         if k not in ('MUJOCO_GL', 'DISPLAY', 'WAYLAND_DISPLAY')}
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.report', 'ref:reacher3',
       f'--out={tmp_path}'], capture_output=True, text=True, cwd=ROOT,
      env=env, check=False)
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert 'GLFW' not in proc.stderr and 'DISPLAY' not in proc.stderr
  # A report of a reference: its selection plot from the per-phase shares.
  assert (tmp_path / 'selection.png').exists()
  assert (tmp_path / 'report.md').read_text().startswith('# reacher3')


def test_a_file_that_is_no_report_is_named_without_out():
  proc = subprocess.run([sys.executable, '-m', 'launch.report', 'README.md'],
                        capture_output=True, text=True, cwd=ROOT, check=False)
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert proc.stderr.strip() == (
      'error: README.md is neither a workdir nor a report.json (a '
      'report.json has "experiment" and "results").')


def test_the_reference_listing_says_what_each_short_name_means():
  lines = {line.split()[0]: line for line in report_cmd.reference_listing()}
  assert set(lines) == {f'ref:{n}' for n in inputs_lib.reference_names()}
  # A short name is the GAE file, and the paper protocol's beside a
  # paper-protocol workdir (the default).
  assert 'gae protocol' in lines['ref:insert4']
  assert lines['ref:insert4'].endswith(
      'beside a paper-protocol workdir it means ref:paper_protocol/insert4')
  with open(os.path.join(baselines.SCORES_DIR, 'paper_protocol',
                         'insert4.json')) as f:
    entries = len(json.load(f)['results'])
  assert lines['ref:paper_protocol/insert4'].endswith(
      f'paper protocol, {entries} entries')
  assert lines['ref:ladder'].endswith(
      'beside a gae-protocol workdir it means ref:ladder_gae')


def test_a_budget_under_five_episodes_leaves_empty_phases_nan_and_quiet():
  success = np.array([[1, 0, 1], [0, 0, 1]])  # 2 runs x 3 episodes
  with warnings.catch_warnings():
    warnings.simplefilter('error')  # numpy's empty-slice warning fails
    per_run = results.run_phase_means(success)
    means = results.phase_means(success)
  # array_split of 3 episodes into 5 phases: [1, 1, 1, 0, 0] episodes.
  np.testing.assert_array_equal(per_run[:, :3], [[1, 0, 1], [0, 0, 1]])
  assert np.isnan(per_run[:, 3:]).all()
  assert means[:3] == [0.5, 0.0, 1.0] and np.isnan(means[3:]).all()
  # With every phase filled it is the plain mean of each slice.
  full = np.arange(20).reshape(2, 10) % 3
  np.testing.assert_array_equal(
      results.run_phase_means(full),
      np.stack([p.mean(1) for p in np.array_split(full, 5, axis=1)], 1))


def test_a_comparison_is_like_for_like_unless_all_pairs(tmp_path):
  # Four methods of the shipped insert4 reference as "mine", against the
  # whole reference: each against the same method and PPO on its network.
  path = os.path.join(os.path.dirname(baselines.__file__), 'scores',
                      'paper_protocol', 'insert4.json')
  with open(path) as f:
    data = json.load(f)
  keep = {'ppo', 'apgt_a0.5', 'ppo_smp', 'apgt_a0.5@smp'}
  data['results'] = [r for r in data['results'] if r['method'] in keep]
  mine = tmp_path / 'mine' / 'report.json'
  mine.parent.mkdir()
  mine.write_text(json.dumps(dict(data, experiment='mine')))
  out = tmp_path / 'cmp'
  report.write_report([str(mine), path], str(out), names=['mine', 'ref'])
  with open(out / 'comparison.json') as f:
    verdicts = json.load(f)['verdicts']
  pairs = {(v['method'], v['reference']) for v in verdicts
           if v['target'] == 'insert4/g'}
  assert pairs == {
      ('ppo [mine]', 'ppo [ref]'), ('apgt_a0.5 [mine]', 'ppo [ref]'),
      ('apgt_a0.5 [mine]', 'apgt_a0.5 [ref]'),
      ('ppo_smp [mine]', 'ppo_smp [ref]'),
      ('apgt_a0.5@smp [mine]', 'ppo_smp [ref]'),
      ('apgt_a0.5@smp [mine]', 'apgt_a0.5@smp [ref]')}
  # The tables hold those methods only.
  text = (out / 'comparison.md').read_text()
  assert '| ptf [ref] |' not in text and '| apgt_a0.5 [ref] |' in text
  report.write_report([str(mine), path], str(out), names=['mine', 'ref'],
                      all_pairs=True)
  with open(out / 'comparison.json') as f:
    everything = json.load(f)['verdicts']
  assert len(everything) > 10 * len(verdicts)
  assert '| ptf [ref] |' in (out / 'comparison.md').read_text()
