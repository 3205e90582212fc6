"""The wheel ships everything: every tracked file under baselines/ and
configs/, and a launch from the installed copy (not the clone) runs methods
that read them, the pretrained smp network among them."""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import pytest

from tests.test_launch import ROOT

# One worker under pytest-xdist: the wheel is built and installed once.
pytestmark = pytest.mark.xdist_group('wheel')

# The top-level packages the wheel installs.
PACKAGES = ('agents', 'baselines', 'configs', 'hetero_suite', 'launch')


def _git(*args):
  """The paths `git ls-files ARGS` names in the clone, those that exist."""
  out = subprocess.run(['git', '-C', ROOT, 'ls-files', '-z', *args],
                       capture_output=True, text=True, check=True).stdout
  # A tracked file deleted in the working tree is not in the tree to ship.
  return [p for p in out.split('\0')
          if p and os.path.isfile(os.path.join(ROOT, p))]


def _pip(*args):
  """Runs `pip ARGS` with this interpreter; fails the test if it fails."""
  proc = subprocess.run([sys.executable, '-m', 'pip', '--no-input',
                         '--disable-pip-version-check', *args],
                        capture_output=True, text=True, check=False)
  assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]


@pytest.fixture(scope='module')
def scratch(tmp_path_factory):
  """A folder outside the clone, its realpath (so prefixes compare)."""
  return pathlib.Path(os.path.realpath(tmp_path_factory.mktemp('wheel')))


@pytest.fixture(scope='module')
def wheel(scratch):
  """The wheel `pip wheel` builds from the working tree.

  Built from a copy: setuptools writes build/ and an .egg-info beside
  setup.py, and those stay out of the clone. The copy is the tree as git
  sees it, tracked files and untracked ones that are not ignored, so no
  __pycache__, virtual environment or old build/ travels with it.
  """
  tree = scratch / 'tree'
  for path in _git('--cached', '--others', '--exclude-standard'):
    (tree / path).parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(os.path.join(ROOT, path), tree / path)
  dist = scratch / 'dist'
  _pip('wheel', '--no-deps', '--no-build-isolation', '-q', '-w', str(dist),
       str(tree))
  shutil.rmtree(tree)
  wheels = sorted(dist.glob('*.whl'))
  assert len(wheels) == 1, wheels
  return wheels[0]


def test_the_wheel_holds_every_tracked_data_file(wheel):
  with zipfile.ZipFile(wheel) as f:
    names = set(f.namelist())
  tracked = _git('baselines', 'configs')
  # The folders without an __init__.py too (baselines/modular, ...).
  assert 'baselines/modular/models.json' in tracked
  missing = sorted(set(tracked) - names)
  assert not missing, f'{len(missing)} tracked files not in the wheel: ' + (
      ', '.join(missing))
  bytecode = sorted(n for n in names
                    if '__pycache__' in n or n.endswith(('.pyc', '.pyo')))
  assert not bytecode, bytecode


def test_the_installed_wheel_runs_the_pretrained_smp_model(wheel, scratch):
  site = scratch / 'site'
  _pip('install', '--no-deps', '-q', '--target', str(site), str(wheel))
  run = scratch / 'run'
  run.mkdir()
  # PYTHONPATH comes before the venv's editable install of the clone.
  env = dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=str(site))
  where = (f'import json, sys, {", ".join(PACKAGES)}\n'
           f'print(json.dumps({{m: sys.modules[m].__file__ '
           f'for m in {PACKAGES}}}))')
  proc = subprocess.run([sys.executable, '-c', where], capture_output=True,
                        text=True, cwd=run, env=env, check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  for package, path in json.loads(proc.stdout).items():
    assert pathlib.Path(os.path.realpath(path)).is_relative_to(site), (
        package, path)
  # configs/ladder.py is not under run/: it resolves to the installed copy.
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.run', '--config=configs/ladder.py',
       '--config.methods=modular_zeroshot_smp,ppo',
       '--config.targets=insert5/g', '--config.num_seeds=2',
       '--config.episodes=4', '--config.ppo.rollout_length=16',
       '--config.ppo.update_epochs=1',
       '--config.ppo.num_envs=2', '--workdir=w'],
      capture_output=True, text=True, cwd=run, env=env, check=False)
  assert proc.returncode == 0, proc.stderr[-3000:]
  with open(run / 'w' / 'report.json') as f:
    rows = {r['method']: r for r in json.load(f)['results']}
  assert set(rows) == {'modular_zeroshot_smp', 'ppo'}
  # The network it ran is one the installed models.json names, by SHA-256.
  with open(site / 'baselines' / 'modular' / 'models.json') as f:
    index = json.load(f)
  used = rows['modular_zeroshot_smp']['pretrained_sha256']
  assert used and all(index[name]['sha256'] == sha
                      for name, sha in used.items()), used
