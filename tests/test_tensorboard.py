"""TensorBoard events (`--config.tensorboard=True`, launch/sweep/tensorboard_log.py).

A tiny quickstart sweep (PPO and apgt_a0.5, two runs of six episodes) is run
from a user's folder with the key, and its events are read back with
TensorBoard's own reader: one directory per run, the episode points equal
to the run's record, the losses to its metrics file, APGT's selected source
to its record's selections. Then the key's absence: no tensorboard folder,
nothing imported, a workdir resumed with or without the key; and the key
refused in one line, before anything is written, without the extra or with
Ray.
"""

import glob
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from configs import quickstart
from launch.sweep import experiment
from launch.sweep import driver as sweep
from launch.sweep import tensorboard_log

# One worker under pytest-xdist: the module's fixture runs once.
pytestmark = pytest.mark.xdist_group('tensorboard')

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The budget of the sweep from the user's folder, and the same as overrides.
TINY = {'num_seeds': 2, 'episodes': 6, 'ppo.rollout_length': 16,
        'ppo.num_envs': 2}
LOSSES = ('losses/policy', 'losses/value', 'losses/entropy',
          'losses/approx_kl')


def _config(**overrides):
  """The quickstart config under `TINY` and `overrides` (dotted keys)."""
  config = quickstart.get_config()
  for key, value in dict(TINY, **overrides).items():
    section, _, leaf = key.rpartition('.')
    (config[section] if section else config)[leaf] = value
  return config


def _scalars(run_dir):
  """{tag: [(step, value)]} of a run's events, by TensorBoard's reader."""
  # Imported here: the tests of the key's absence block the package.
  from tensorboard.backend.event_processing import event_accumulator  # pylint: disable=import-outside-toplevel
  # 0: keep every point (the reader samples 10,000 by default).
  events = event_accumulator.EventAccumulator(
      run_dir, size_guidance={event_accumulator.SCALARS: 0})
  events.Reload()
  return {tag: [(e.step, e.value) for e in events.Scalars(tag)]
          for tag in events.Tags()['scalars']}


@pytest.fixture(scope='module')
def workdir(tmp_path_factory):
  """The workdir of the tiny sweep, run with the key from a user's folder."""
  folder = tmp_path_factory.mktemp('user')
  args = ['--config=configs/quickstart.py', '--config.tensorboard=True'] + [
      f'--config.{k}={v}' for k, v in TINY.items()] + ['--workdir=w']
  proc = subprocess.run([sys.executable, '-m', 'launch.run', *args],
                        cwd=folder, capture_output=True, text=True,
                        check=False, env=dict(os.environ, MUJOCO_GL='egl',
                                              PYTHONPATH=ROOT))
  assert proc.returncode == 0, proc.stderr[-3000:]
  return str(folder / 'w')


def _records(workdir):
  """Every job record of `workdir`, with the path of its metrics file."""
  out = []
  for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
    with open(path) as f:
      record = json.load(f)
    key = os.path.basename(path)[:-len('.json')]
    out.append((record, os.path.join(workdir, 'metrics', key + '.jsonl')))
  return out


def _run_dir(workdir, record, seed):
  return tensorboard_log.run_logdir(workdir, record['target'],
                                    record['method'], seed)


def test_one_event_directory_per_run(workdir):
  found = sorted(os.path.relpath(os.path.dirname(p), os.path.join(
      workdir, 'tensorboard')) for p in glob.glob(os.path.join(
          workdir, 'tensorboard', '**', 'events.out.tfevents.*'),
          recursive=True))
  assert found == [os.path.join('reacher3_g', method, f'seed_{seed}')
                   for method in ('apgt_a0.5', 'ppo') for seed in (0, 1)]


def test_episode_points_are_the_records_episodes(workdir):
  records = _records(workdir)
  assert sorted(r['method'] for r, _ in records) == ['apgt_a0.5', 'ppo']
  for record, _ in records:
    for i, seed in enumerate(record['seeds']):
      tags = _scalars(_run_dir(workdir, record, seed))
      success, returns = tags['episode/success'], tags['episode/return']
      episodes = len(record['success'][i])
      assert episodes == TINY['episodes']
      assert [s for s, _ in success] == list(range(1, episodes + 1))
      assert [s for s, _ in returns] == list(range(1, episodes + 1))
      assert [v for _, v in success] == record['success'][i]
      # The record rounds to 4 decimals, the events hold float32.
      assert [v for _, v in returns] == pytest.approx(record['returns'][i],
                                                      abs=1e-4)


def test_losses_are_the_metrics_of_every_update(workdir):
  for record, metrics_path in _records(workdir):
    with open(metrics_path) as f:
      lines = [json.loads(line) for line in f]
    for i, seed in enumerate(record['seeds']):
      # The updates of the run while it learned (it is frozen at its
      # budget): as the record's `updates.episodes_done` says.
      learned = [m for m in lines if m['episodes_done'][i] < TINY['episodes']]
      assert len(learned) == sum(
          done[i] < TINY['episodes']
          for done in record['updates']['episodes_done'])
      tags = _scalars(_run_dir(workdir, record, seed))
      for tag in LOSSES:
        assert [s for s, _ in tags[tag]] == list(range(1, len(learned) + 1))
        # The metrics file rounds to 5 decimals.
        assert [v for _, v in tags[tag]] == pytest.approx(
            [m[tag][i] for m in learned], abs=2e-5, rel=1e-5)


def test_apgt_runs_show_the_selected_source_and_ppo_none(workdir):
  for record, _ in _records(workdir):
    for i, seed in enumerate(record['seeds']):
      tags = _scalars(_run_dir(workdir, record, seed))
      selection = sorted(t for t in tags if t.startswith('selection/'))
      if record['method'] == 'ppo':
        assert selection == []
        continue
      assert record['sources'] == [f'reacher2/G{k}' for k in range(1, 5)]
      assert {'selection/source'} | {
          f'selection/share/{s}' for s in record['sources']} <= set(selection)
      # The record's per-update choices (one-hot for APGT), the updates it
      # counts (rows of zeros: the run was frozen).
      choices = np.array(record['updates']['selection'])[:, i]
      counted = choices[choices.sum(1) > 0]
      assert [v for _, v in tags['selection/source']] == list(
          counted.argmax(1).astype(float))
      for k, source_id in enumerate(record['sources']):
        assert [v for _, v in tags[f'selection/share/{source_id}']] == list(
            counted[:, k].astype(float))


def test_a_workdir_made_with_the_key_resumes_without_it(workdir, capsys):
  before = {p: os.path.getmtime(p) for p in glob.glob(os.path.join(
      workdir, 'tensorboard', '**', 'events.*'), recursive=True)}
  sweep.run(_config(tensorboard=False), workdir, command='resume')
  assert '0 jobs to run, 4 runs already done' in capsys.readouterr().out
  assert {p: os.path.getmtime(p) for p in before} == before


def _block_tensorboard(monkeypatch):
  """Makes `import tensorboard` (and torch's writer) fail, as uninstalled."""
  for name in ('tensorboard', 'torch.utils.tensorboard'):
    monkeypatch.setitem(sys.modules, name, None)


def test_without_the_key_no_events_nor_the_package_and_resume_with_it(
    tmp_path, monkeypatch):
  workdir = str(tmp_path / 'w')
  small = {'methods': 'ppo', 'num_seeds': 1, 'episodes': 2,
           'num_workers': 1}
  with monkeypatch.context() as patch:
    _block_tensorboard(patch)  # Nothing may import it without the key.
    sweep.run(_config(**small), workdir, command='no key')
  assert os.path.isfile(os.path.join(workdir, 'report.md'))
  assert not os.path.exists(os.path.join(workdir, 'tensorboard'))
  # The key changes no number: the workdir takes it, and its new run (seed
  # 1) writes events, the one trained before none.
  sweep.run(_config(**dict(small, num_seeds=2, tensorboard=True)), workdir,
            command='with the key')
  runs = os.path.join(workdir, 'tensorboard', 'reacher3_g', 'ppo')
  assert sorted(os.listdir(runs)) == ['seed_1']
  assert [s for s, _ in _scalars(os.path.join(runs, 'seed_1'))[
      'episode/success']] == [1, 2]


def test_the_key_without_tensorboard_is_one_line_before_anything(
    tmp_path, monkeypatch):
  _block_tensorboard(monkeypatch)
  workdir = str(tmp_path / 'w')
  with pytest.raises(ValueError) as err:
    sweep.run(_config(tensorboard=True), workdir)
  assert str(err.value) == ("--config.tensorboard=True needs TensorBoard: "
                            "pip install -e '.[tensorboard]'")
  assert not os.path.exists(workdir)


def test_the_key_with_ray_is_refused_before_anything(tmp_path):
  workdir = str(tmp_path / 'w')
  with pytest.raises(ValueError, match='--launcher=local') as err:
    sweep.run(_config(tensorboard=True), workdir, launcher='ray')
  assert '\n' not in str(err.value)
  assert not os.path.exists(workdir)


def _writer(tmp_path, budget=3, budget_unit='episodes', seeds=(0, 1)):
  job = experiment.Job('reacher3/g', 'ptf', tuple(seeds),
                       (('reacher2/G1', 'a.pt'), ('reacher2/G2', 'b.pt')))
  return job, tensorboard_log.JobWriter(str(tmp_path), job, budget,
                                        budget_unit)


def test_frozen_and_idle_runs_get_no_update_points(tmp_path):
  job, writer = _writer(tmp_path)
  loss = np.array([0.5, 1.5])
  try:
    # PTF's option choices since the last update: run 1 made none.
    writer.update({'losses/policy': loss,
                   'selection/counts': np.array([[1, 3], [0, 0]]),
                   'selection/source': np.array([1.0, 0.0])}, np.array([0, 0]))
    # The segments loop: run 0 did not update.
    writer.update({'losses/policy': loss, 'updated': np.array([0.0, 1.0])},
                  np.array([1, 1]))
    # Run 1 has its 3 episodes: frozen.
    writer.update({'losses/policy': loss}, np.array([2, 3]))
  finally:
    writer.close()
  first, second = (_scalars(tensorboard_log.run_logdir(
      str(tmp_path), job.target, job.method, seed)) for seed in job.seeds)
  assert first['losses/policy'] == [(1, 0.5), (2, 0.5)]
  assert first['selection/source'] == [(1, 1.0)]
  assert first['selection/share/reacher2/G2'] == [(1, 0.75)]
  assert second['losses/policy'] == [(1, 1.5), (2, 1.5)]
  assert 'selection/source' not in second


def test_a_budget_of_updates_stops_the_points_at_it(tmp_path):
  job, writer = _writer(tmp_path, budget=2, budget_unit='updates', seeds=(4,))
  try:
    for _ in range(3):  # The third comes after the run froze, mid-episode.
      writer.update({'losses/value': np.array([2.0])}, np.array([0]))
  finally:
    writer.close()
  tags = _scalars(tensorboard_log.run_logdir(str(tmp_path), job.target,
                                             job.method, 4))
  assert tags['losses/value'] == [(1, 2.0), (2, 2.0)]


def test_a_redone_job_starts_its_runs_events_afresh(tmp_path):
  job, writer = _writer(tmp_path, seeds=(0,))
  writer.episodes(np.array([0]), np.array([-3.0]), np.array([True]))
  writer.close()
  _, writer = _writer(tmp_path, seeds=(0,))
  writer.episodes(np.array([0]), np.array([-1.0]), np.array([False]))
  writer.close()
  run_dir = tensorboard_log.run_logdir(str(tmp_path), job.target, job.method,
                                       0)
  assert len(os.listdir(run_dir)) == 1
  assert _scalars(run_dir)['episode/return'] == [(1, -1.0)]
