"""`python -m launch.watch`: a trained run's deterministic episode beside
PPO's of the same seed, from a folder outside the clone, for a shipped
method and for a plug-in (built again with its sources); each episode's
last frame its own; bad values one line before anything is rendered. And
a sweep's end: `watch` and `evaluation_episodes` in its report."""

import os
import subprocess
import sys
import textwrap

import imageio.v2 as imageio
import numpy as np
import pytest

from launch.sweep import watching as watch
from launch.sweep import driver as sweep
from tests.test_launch import ROOT, _tiny

# A plug-in that, as a transfer agent, cannot be built without its
# sources: watching it must build it again with them.
PLUGIN = textwrap.dedent('''\
    """A plug-in for tests/test_watch.py."""
    from agents.ppo import PPO


    class Sourced(PPO):

      def __init__(self, task, seeds, config=None, sources=()):
        if not sources:
          raise ValueError('Sourced needs at least one source model.')
        super().__init__(task, seeds, config)
        self.source_ids = [s.source_id for s in sources]
    ''')
PLUGIN_METHOD = 'watch_plugins:Sourced'


@pytest.fixture(scope='module')
def workdir(tmp_path_factory):
  root = tmp_path_factory.mktemp('watch')
  (root / 'watch_plugins.py').write_text(PLUGIN)
  sys.path.insert(0, str(root))
  try:
    out = root / 'wd'
    sweep.run(_tiny(methods=f'ppo,apgt_a0.5,{PLUGIN_METHOD}', num_seeds=3,
                    targets='reacher3/g', watch=True,
                    evaluation_episodes=10), str(out))
  finally:
    sys.path.remove(str(root))
  return out


def _cli(workdir, *args):
  env = dict(os.environ, MUJOCO_GL='egl',
             PYTHONPATH=f'{workdir.parent}{os.pathsep}{ROOT}')
  return subprocess.run([sys.executable, '-m', 'launch.watch', str(workdir),
                         *args], capture_output=True, text=True,
                        cwd=str(workdir.parent), env=env, check=False)


@pytest.mark.parametrize('method', ['apgt_a0.5', PLUGIN_METHOD])
def test_watch_writes_the_run_beside_ppos(workdir, method):
  gif = workdir.parent / f'{method.replace(":", "-")}.gif'
  proc = _cli(workdir, f'--method={method}', '--run=best', '--size=64',
              f'--output={gif}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert proc.stdout.strip().splitlines()[-1] == str(gif)
  assert 'acting as PPO' not in proc.stdout  # Its own agent, rebuilt.
  frames = imageio.mimread(gif)
  # Two panels of 64 px, each under a title bar.
  assert frames[0].shape[:2] == (64 + watch._TITLE_HEIGHT, 128)  # pylint: disable=protected-access
  assert len(frames) >= 2


def test_a_plugin_is_built_again_with_its_sources(workdir):
  sys.path.insert(0, str(workdir.parent))
  try:
    records = watch._records(str(workdir))  # pylint: disable=protected-access
    key, record, _ = watch.choose(records, method=PLUGIN_METHOD)
    agent = watch.load_agent(str(workdir), key, record)
  finally:
    sys.path.remove(str(workdir.parent))
  assert type(agent).__name__ == 'Sourced' and agent.source_ids


def test_the_run_is_the_median_best_or_a_seed(workdir):
  records = watch._records(str(workdir))  # pylint: disable=protected-access
  _, record, _ = watch.choose(records, method='ppo', run='best')
  finals = watch.final_success(record)
  by_seed = dict(zip(record['seeds'], finals, strict=True))
  _, _, best = watch.choose(records, method='ppo', run='best')
  _, _, median = watch.choose(records, method='ppo', run='median')
  assert by_seed[best] == max(finals)
  assert by_seed[median] == sorted(finals)[1]
  assert watch.choose(records, method='ppo', run='2')[2] == 2
  # The default method: the first that is not PPO.
  assert watch.choose(records)[1]['method'] != 'ppo'


def test_an_episodes_last_frame_is_its_own(workdir):
  records = watch._records(str(workdir))  # pylint: disable=protected-access
  key, record, seed = watch.choose(records, method='ppo')
  agent = watch.load_agent(str(workdir), key, record)
  frames, steps, _ = watch.episode(agent, record, seed, 2.0, 'fixed', 32)
  assert len(frames) == steps + 1
  # The last frame is the end of this episode, not a reset's first frame
  # of the next: it differs from the episode's first.
  assert not np.array_equal(frames[-1], frames[0])


BAD = [({'target': 'insert4/g'}, '--target=insert4/g is not in the workdir; '
        'valid: reacher3/g.'),
       ({'method': 'ptf'}, '--method=ptf has no runs on reacher3/g; valid: '),
       ({'run': '99'}, "--run=99 is not 'median', 'best' or a seed of "),
       ({'output': 'out.png'}, '--output=out.png is neither a .gif nor a '
        '.mp4.'),
       ({'camera': 'side'}, "Unknown camera 'side'; valid: fixed, follow.")]


@pytest.mark.parametrize('kwargs, says', BAD)
def test_bad_values_are_refused_before_anything_is_rendered(
    workdir, kwargs, says, monkeypatch):
  monkeypatch.chdir(workdir.parent)
  rendered = []
  monkeypatch.setattr(watch, 'episode', lambda *a: rendered.append(a))
  with pytest.raises(ValueError) as err:
    watch.watch(str(workdir), **dict({'method': 'ppo'}, **kwargs))
  assert str(err.value).startswith(says) and '\n' not in str(err.value)
  assert not rendered and not (workdir.parent / 'out.png').exists()


def test_a_bad_value_on_the_command_line_is_one_line(workdir):
  proc = _cli(workdir, '--run=99')
  assert proc.returncode == 1 and 'Traceback' not in proc.stderr
  assert proc.stderr.strip().splitlines()[-1].startswith(
      "error: --run=99 is not 'median', 'best' or a seed of "), proc.stderr


def test_the_sweep_makes_one_per_method_and_the_report_links_them(workdir):
  # `--config.watch=True`: the median run of each method but PPO, beside
  # PPO's.
  gifs = sorted(p.name for p in (workdir / 'watch').glob('*.gif'))
  assert [g.split('__')[1] for g in gifs] == ['apgt_a0.5',
                                              'watch_plugins-Sourced']
  report = (workdir / 'report.md').read_text()
  assert '## Watch' in report
  for gif in gifs:
    assert f'(watch/{gif})' in report


def test_the_sweep_evaluates_each_run_and_the_report_shows_it(workdir):
  # `--config.evaluation_episodes=10`: each run's mean action on 10 fresh
  # episodes, per method, in evaluation.json and the report.
  import json  # pylint: disable=import-outside-toplevel
  found = json.loads((workdir / 'evaluation.json').read_text())
  assert found['episodes'] == 10
  rows = {r['method']: r for r in found['results']}
  assert set(rows) == {'ppo', 'apgt_a0.5', PLUGIN_METHOD}
  assert all(len(r['success']) == 3 and r['episodes'] == 10
             for r in rows.values())
  report = (workdir / 'report.md').read_text()
  assert '## Deterministic evaluation' in report
  ppo = rows['ppo']
  assert (f'| reacher3/g | ppo | {ppo["iqm"]:.2f} [{ppo["ci95"][0]:.2f}, '
          f'{ppo["ci95"][1]:.2f}] | 3 |') in report
  reported = json.loads((workdir / 'report.json').read_text())
  assert reported['evaluation']['results'] == found['results']
