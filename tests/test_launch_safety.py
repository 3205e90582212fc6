"""The launcher keeps what it has: shipped models, workdirs in use, source
provenance; its report and Ray errors are one line; its workers die with it.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

import baselines
from launch.scoring import report
from launch.sweep import driver as sweep
from tests.test_launch import ROOT, _cli, _report, _scores, _tiny


def _children(pid):
  """Pids of the live (not zombie) processes whose parent is `pid`."""
  found = []
  for entry in os.listdir('/proc'):
    if not entry.isdigit():
      continue
    try:
      with open(f'/proc/{entry}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    except OSError:
      continue
    if int(fields[1]) == pid and fields[0] != 'Z':
      found.append(int(entry))
  return found


def _alive(pid):
  try:
    with open(f'/proc/{pid}/stat') as f:
      return f.read().rsplit(')', 1)[1].split()[0] != 'Z'
  except OSError:
    return False


def _sha(path):
  return subprocess.run(['sha256sum', path], capture_output=True, text=True,
                        check=True).stdout.split()[0]


def test_small_sources_run_leaves_shipped_models_alone(tmp_path):
  # Every shipped file, those of every protocol.
  shipped = sorted(os.path.relpath(os.path.join(d, f), baselines.SOURCES_DIR)
                   for d, _, files in os.walk(baselines.SOURCES_DIR)
                   for f in files)
  assert 'reacher2_G1.pt' in shipped and 'paper/reacher2_G1.pt' in shipped
  before = {f: _sha(os.path.join(baselines.SOURCES_DIR, f)) for f in shipped}
  workdir = tmp_path / 'wd'
  proc = _cli('--config=configs/sources.py', '--config.targets=reacher2/G1',
              '--config.num_seeds=1', '--config.episodes=4',
              '--config.ppo.rollout_length=16', '--config.ppo.num_envs=2',
              f'--workdir={workdir}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  after = {f: _sha(os.path.join(baselines.SOURCES_DIR, f)) for f in shipped}
  assert after == before
  # Exported into the workdir, with the command actually run.
  assert (workdir / 'sources' / 'reacher2_G1.pt').exists()
  index = json.loads((workdir / 'sources' / 'sources.json').read_text())
  assert '--config.episodes=4' in index['command']
  assert f'sources: {workdir / "sources"}' in proc.stdout
  # Exporting over the shipped models is refused before training...
  proc = _cli('--config=configs/sources.py', '--config.targets=reacher2/G1',
              f'--config.export_sources_to={baselines.SOURCES_DIR}',
              f'--workdir={tmp_path / "wd2"}')
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert '--overwrite' in proc.stderr and 'reacher2_G1.pt' in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert not (tmp_path / 'wd2').exists()
  # ... and allowed with --overwrite (here into a copy of them).
  copy = tmp_path / 'copy'
  shutil.copytree(baselines.SOURCES_DIR, copy)
  proc = _cli('--config=configs/sources.py', '--config.targets=reacher2/G1',
              '--config.num_seeds=1', '--config.episodes=4',
              '--config.ppo.rollout_length=16', '--config.ppo.num_envs=2',
              f'--config.export_sources_to={copy}', '--overwrite',
              f'--workdir={workdir}')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert _sha(str(copy / 'reacher2_G1.pt')) != before['reacher2_G1.pt']
  assert _sha(str(copy / 'reacher2_G2.pt')) == before['reacher2_G2.pt']


def test_ray_missing_fails_before_the_workdir(tmp_path, monkeypatch):
  monkeypatch.setitem(sys.modules, 'ray', None)  # `import ray` fails.
  workdir = tmp_path / 'wd'
  with pytest.raises(ValueError, match=r"needs Ray: pip install"):
    sweep.run(_tiny(), str(workdir), launcher='ray')
  assert not workdir.exists()


@pytest.mark.parametrize('make,message', [
    (lambda p: p.mkdir(), 'is not a workdir'),
    (lambda p: (p.mkdir(), (p / 'config.json').write_text('{}')),
     'holds no finished runs'),
    (lambda p: p.write_text('# insert4\n'), 'neither a workdir nor a '
     'report.json'),
])
def test_report_of_bad_input_is_one_line(tmp_path, make, message):
  path = tmp_path / 'input'
  make(path)
  proc = subprocess.run(
      [sys.executable, '-m', 'launch.report', str(path),
       f'--out={tmp_path / "out"}'], capture_output=True, text=True, cwd=ROOT,
      check=False)
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert message in proc.stderr
  assert proc.stderr.strip().count('\n') == 0, proc.stderr
  assert not (tmp_path / 'out' / 'report.md').exists()


def test_workers_exit_when_the_driver_is_killed(tmp_path):
  workdir = tmp_path / 'wd'
  driver = subprocess.Popen(
      [sys.executable, '-m', 'launch.run', '--config=configs/reacher3.py',
       '--config.targets=reacher3/g', '--config.methods=ppo',
       '--config.num_seeds=2', '--config.episodes=5000',
       # Two jobs for the two workers (a cell is one job by default).
       '--config.seeds_per_job=1',
       f'--workdir={workdir}'], cwd=ROOT, stdout=subprocess.DEVNULL,
      stderr=subprocess.DEVNULL, env=dict(os.environ, MUJOCO_GL='egl'))
  try:
    # Both workers have started their jobs once their metrics files exist.
    deadline = time.time() + 120
    while time.time() < deadline and len(
        list((workdir / 'metrics').glob('*.jsonl'))
        if (workdir / 'metrics').exists() else []) < 2:
      time.sleep(0.5)
    children = _children(driver.pid)
    assert len(children) >= 2, children
  finally:
    driver.send_signal(signal.SIGKILL)
    driver.wait()
  deadline = time.time() + 10
  while time.time() < deadline and any(_alive(p) for p in children):
    time.sleep(0.25)
  left = [p for p in children if _alive(p)]
  for pid in left:  # Do not leave them to the rest of the test run.
    os.kill(pid, signal.SIGKILL)
  assert not left, f'orphaned workers still alive: {left}'


def test_one_sweep_per_workdir_and_no_stale_lock(tmp_path):
  workdir = tmp_path / 'wd'
  workdir.mkdir()
  holder = subprocess.Popen(
      [sys.executable, '-c', 'import sys, time\n'
       'from launch.sweep import workdir\n'
       f'lock = workdir.Lock({str(workdir)!r}).__enter__()\n'
       'print("locked", flush=True)\ntime.sleep(120)'],
      cwd=ROOT, stdout=subprocess.PIPE, text=True)
  try:
    assert holder.stdout.readline().strip() == 'locked'
    with pytest.raises(ValueError,
                       match=f'workdir {workdir} is in use by pid '
                       f'{holder.pid}'):
      sweep.run(_tiny(), str(workdir))
    assert not (workdir / 'config.json').exists()
    proc = _cli('--config=configs/reacher3.py', f'--workdir={workdir}')
    assert proc.returncode != 0 and 'Traceback' not in proc.stderr
    assert f'in use by pid {holder.pid}' in proc.stderr
  finally:
    holder.send_signal(signal.SIGKILL)  # Dies holding the lock.
    holder.wait()
  sweep.run(_tiny(), str(workdir))  # The kernel released it: no stale lock.
  assert _report(str(workdir))['results']


def test_changed_sources_are_refused(tmp_path):
  sources = tmp_path / 'sources'
  shutil.copytree(baselines.SOURCES_DIR, sources)
  config = _tiny(methods='apgt_a0.5', sources_dir=str(sources))
  workdir = str(tmp_path / 'wd')
  sweep.run(config, workdir)
  with open(os.path.join(workdir, 'config.json')) as f:
    stored = json.load(f)['source_sha256']
  assert stored['reacher2/G1'] == _sha(str(sources / 'reacher2_G1.pt'))
  for path in (tmp_path / 'wd' / 'runs').glob('*.json'):
    assert json.loads(path.read_text())['source_sha256'] == stored
  shutil.copy(sources / 'reacher2_G2.pt', sources / 'reacher2_G1.pt')
  with pytest.raises(ValueError, match=r'source models changed.*'
                     r'reacher2/G1: SHA-256 differs'):
    sweep.run(_tiny(methods='apgt_a0.5', sources_dir=str(sources),
                    num_seeds=3), workdir)
  # PPO alone uses no sources: its runs do not depend on them; adding a
  # transfer method later hashes them, and dropping it keeps the hashes.
  ppo = str(tmp_path / 'ppo')
  sweep.run(_tiny(sources_dir=str(sources)), ppo)
  with open(os.path.join(ppo, 'config.json')) as f:
    assert json.load(f)['source_sha256'] == {}
  sweep.run(_tiny(methods='ppo,apgt_a0.5', sources_dir=str(sources)), ppo)
  sweep.run(_tiny(sources_dir=str(sources)), ppo)
  with open(os.path.join(ppo, 'config.json')) as f:
    assert len(json.load(f)['source_sha256']) == 4


# With the docs' commands, which stop every Ray on the machine (xdist).
@pytest.mark.xdist_group('ray')
def test_ray_cluster_started_apart(tmp_path):
  pytest.importorskip('ray')
  port = 6391
  env = dict(os.environ)
  env.pop('RAY_AUTH_MODE', None)
  start = subprocess.run(
      ['ray', 'start', '--head', f'--port={port}', '--num-cpus=2',
       '--include-dashboard=false', '--disable-usage-stats'],
      capture_output=True, text=True, check=False, env=env)
  assert start.returncode == 0, start.stderr[-2000:]
  try:
    # As the README's recipe: the driver sends the cluster's token.
    on_cluster = tmp_path / 'cluster'
    args = ['--config=configs/reacher3.py', '--config.targets=reacher3/g',
            '--config.methods=ppo', '--config.num_seeds=2',
            '--config.episodes=5', '--config.ppo.rollout_length=16',
            '--config.ppo.num_envs=2']
    proc = subprocess.run(
        [sys.executable, '-m', 'launch.run', *args, '--launcher=ray',
         f'--ray_address=127.0.0.1:{port}', f'--workdir={on_cluster}'],
        capture_output=True, text=True, cwd=ROOT, check=False,
        env=dict(env, MUJOCO_GL='egl', RAY_AUTH_MODE='token'))
    assert proc.returncode == 0, proc.stderr[-3000:]
    local = tmp_path / 'local'
    proc = _cli(*args, f'--workdir={local}')
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert _scores(str(on_cluster)) == _scores(str(local))
  finally:
    subprocess.run(['ray', 'stop', '--force'], capture_output=True,
                   check=False)
  # A stopped cluster: a clear one-line error, nothing written; and a run
  # without an address starts its own Ray rather than attaching to it.
  gone = tmp_path / 'gone'
  proc = _cli(*args, '--launcher=ray', f'--ray_address=127.0.0.1:{port}',
              f'--workdir={gone}')
  assert proc.returncode != 0 and 'Traceback' not in proc.stderr
  assert f'cannot connect to the Ray cluster at 127.0.0.1:{port}' in (
      proc.stderr)
  assert proc.stderr.strip().count('\n') == 0, proc.stderr[-3000:]
  assert not gone.exists()
  own = tmp_path / 'own'
  proc = _cli(*args, '--launcher=ray', f'--workdir={own}')
  assert proc.returncode == 0, proc.stderr[-3000:]
  assert _scores(str(own)) == _scores(str(local))


def test_report_json_keeps_per_run_scores(tmp_path):
  workdir = str(tmp_path / 'wd')
  sweep.run(_tiny(), workdir)
  for result in _report(workdir)['results']:
    assert len(result['final_success']['per_run']) == 2
    assert result['time_limit'] == 2.0
  assert report.write_report([workdir], workdir).endswith('report.md')


def test_the_docs_commands_run_from_a_folder_outside_the_repo(tmp_path):
  # `configs/...` and `baselines/...` name nothing under tmp_path: they mean
  # the installed package's files.
  env = dict(os.environ, MUJOCO_GL='egl', PYTHONPATH=ROOT)

  def run(module, *args):
    return subprocess.run([sys.executable, '-m', module, *args],
                          capture_output=True, text=True, cwd=tmp_path,
                          env=env, check=False)

  proc = run('launch.run', '--config=configs/reacher3.py',
             '--config.targets=reacher3/g', '--config.methods=ppo,apgt_a0.5',
             '--config.sources_dir=baselines/sources/paper',
             '--config.num_seeds=1', '--config.episodes=5',
             '--config.ppo.rollout_length=16', '--config.ppo.num_envs=2',
             '--workdir=w')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert (tmp_path / 'w' / 'report.md').exists()
  config = json.loads((tmp_path / 'w' / 'config.json').read_text())
  assert config['sources_dir'] == os.path.join(ROOT, 'baselines', 'sources',
                                               'paper')
  assert not (tmp_path / 'baselines').exists()
  # The shipped input-rule study and reference scores, by the docs' names.
  proc = run('launch.input_rules', 'baselines/input_rules', '--out=rules')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert (tmp_path / 'rules' / 'input_rules.md').exists()
  proc = run('launch.report', '--paper_table=III',
             'baselines/scores/reacher3.json', 'baselines/scores/reacher4.json',
             '--out=tables')
  assert proc.returncode == 0, proc.stderr[-2000:]
  assert (tmp_path / 'tables' / 'paper_table_III.md').exists()
