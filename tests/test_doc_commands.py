"""Every shell block of the README and of docs/*.md runs, from a folder that
is not the repository, as a user with the package installed would run it.

Each file's ```sh blocks run in order, as one bash script (`set -e`), in a
scratch folder of their own; the Python module blocks of every page
(`\"\"\"my_agent.py: ...`, tests/test_readme.py) are written there first,
as the reader who follows a page's link writes them. The commands run as
written, with the same flags; the only change is a small budget appended
to each command that trains (`TINY`, the last flag wins), so that the
60-odd commands take minutes, not days. Everything else is real: MuJoCo,
the shipped configs, sources and pretrained models by their docs' names,
Ray's own `ray start`.

Two kinds of command do not run here, and are checked instead:
- `pip install ...`: the test runs in the environment that line installs
  (CI's own first step);
- `python -m pytest ...`: this test is part of that suite; the files a
  subset leaves out must exist.

A comparison against the shipped references (`launch.report ... ref:NAME`,
`launch.input_rules`) is refused at a tiny budget, and must be: such a
refusal passes if it is the settings refusal that names the 5 episodes
(`episode budget 5 vs ...`, `ran 5 episodes of ...`), one line, exit 1.

The repository's shipped files are hashed before and after: a docs command
that writes into them from the user's folder fails the test. Files run two
at a time (2 cores), each in its own process tree.
"""

import concurrent.futures
import glob
import hashlib
import os
import re
import shutil
import subprocess
import sys

import pytest

# One worker under pytest-xdist (pytest.ini): the module's fixture runs every
# docs command once, and the docs' `ray stop` would stop another test's Ray;
# the other tests that start Ray share this group.
pytestmark = pytest.mark.xdist_group('ray')

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FILES = [os.path.join(ROOT, 'README.md')] + sorted(
    glob.glob(os.path.join(ROOT, 'docs', '*.md')))
BIN = os.path.dirname(sys.executable)

# The budget appended to each training command (the docs' own budgets are
# for real use): one run of 5 episodes (one per phase), short rollouts, one
# pass over each rollout (still in its minibatches), in this process. The
# one pass takes a tiny paper-tier sweep from 42 s to 16 s: ten passes of
# Adam steps were most of the docs' commands' time.
TINY = {
    'launch.run': ('--config.num_seeds=1 --config.episodes=5 '
                   '--config.ppo.rollout_length=16 --config.ppo.num_envs=2 '
                   '--config.ppo.update_epochs=1 --config.num_workers=1'),
    'launch.pretrain': ('--rounds=1 --steps=2 --batch=16 --rollout_steps=20 '
                        '--envs=2 --eval_episodes=1'),
    'launch.sources_quality': ('--episodes=2 --envs=2 --target_episodes=2 '
                               '--eval_episodes=2'),
}
# Shipped folders a docs command writes into, given by name: copied into the
# scratch folder first (a local path wins over the shipped one), so the
# command writes the copy.
WRITTEN = ('baselines/sources',)

_HEADER = r'''
set -e
PY={python}
export MUJOCO_GL=egl
python() {{
  if [ "$1" != -m ]; then "$PY" "$@"; return; fi
  case "$2" in
    launch.run) "$PY" "$@" {run} ;;
    launch.pretrain) "$PY" "$@" {pretrain} ;;
    launch.sources_quality) "$PY" "$@" {quality} ;;
    pytest)
      for arg in "$@"; do case "$arg" in --ignore=*)
        [ -e "{root}/${{arg#--ignore=}}" ] || {{ echo "missing ${{arg#--ignore=}}" >&2; return 1; }} ;;
      esac; done
      echo "(pytest not rerun from inside the suite)" ;;
    launch.report|launch.input_rules)
      local err rc=0
      err=$("$PY" "$@" 2>&1 >/dev/null) || rc=$?
      if [ $rc -ne 0 ]; then
        echo "$err" >&2
        case "$err" in
          "error: cannot compare "*"episode budget 5 vs "*|"error: "*" ran 5 episodes of "*)
            [ "$(echo "$err" | wc -l)" -eq 1 ] || return 1 ;;
          *) return $rc ;;
        esac
      fi ;;
    *) "$PY" "$@" ;;
  esac
}}
pip() {{ echo "(pip skipped: this is the environment it installs)"; }}
ray() {{ "{bin}/ray" "$@"; }}
'''


def _rel(path):
  return os.path.relpath(path, ROOT)


def sh_blocks(path):
  with open(path) as f:
    return re.findall(r'```sh\n(.*?)```', f.read(), re.S)


def module_blocks():
  """{file name: code} of every doc's module blocks: a command may name a
  file another page defines (the README's `kickstart.py`, docs/plugins.md),
  and says where it is."""
  modules = {}
  for path in FILES:
    with open(path) as f:
      blocks = re.findall(r'```python\n(.*?)```', f.read(), re.S)
    modules.update((m.group(1), b) for b in blocks
                   if (m := re.match(r'"""(\w+\.py): ', b)))
  return modules


def script(path):
  """The bash script that runs `path`'s shell blocks in order."""
  header = _HEADER.format(python=sys.executable, bin=BIN, root=ROOT,
                          run=TINY['launch.run'],
                          pretrain=TINY['launch.pretrain'],
                          quality=TINY['launch.sources_quality'])
  body = '\n'.join(sh_blocks(path))
  if 'ray start' in body:
    header += f'trap "\\"{BIN}/ray\\" stop --force >/dev/null 2>&1" EXIT\n'
  return header + body


def _shipped_hash():
  digest = hashlib.sha256()
  for dirpath, dirnames, names in sorted(os.walk(os.path.join(ROOT,
                                                              'baselines'))):
    dirnames.sort()
    for name in sorted(names):
      if name.endswith('.pyc'):
        continue
      full = os.path.join(dirpath, name)
      digest.update(full.encode())
      with open(full, 'rb') as f:
        digest.update(f.read())
  return digest.hexdigest()


def _run_file(path, folder):
  os.makedirs(folder)
  for name, code in module_blocks().items():
    with open(os.path.join(folder, name), 'w') as f:
      f.write(code)
  body = '\n'.join(sh_blocks(path))
  for shipped in WRITTEN:
    if shipped in body:
      shutil.copytree(os.path.join(ROOT, shipped),
                      os.path.join(folder, shipped))
  # PYTHONPATH: the repository's packages, as an editable install gives them
  # (the scratch folder is not the repository: nothing resolves through it).
  env = dict(os.environ, PYTHONPATH=ROOT)
  env.pop('RAY_ADDRESS', None)
  return subprocess.run(['bash', '-c', script(path)], cwd=folder, env=env,
                        capture_output=True, text=True, check=False,
                        start_new_session=True)


@pytest.fixture(scope='module')
def ran(tmp_path_factory):
  """{file: CompletedProcess} of every file with shell blocks, two at once,
  and whether the shipped files were left as they were."""
  before = _shipped_hash()
  base = tmp_path_factory.mktemp('user')
  # The file with the most commands first, so that the two workers end
  # together (docs/results.md alone is about half of the commands).
  files = sorted((p for p in FILES if sh_blocks(p)), key=lambda p: -sum(
      b.count('python -m') + 4 * b.count('for ') for b in sh_blocks(p)))
  with concurrent.futures.ThreadPoolExecutor(2) as pool:
    futures = {p: pool.submit(_run_file, p, str(base / _rel(p).replace(
        os.sep, '_'))) for p in files}
    results = {p: f.result() for p, f in futures.items()}
  return results, before == _shipped_hash()


def test_the_docs_have_shell_blocks_and_every_training_budget_is_cut():
  blocks = [b for p in FILES for b in sh_blocks(p)]
  assert len(blocks) >= 15
  # Every command that trains is one of TINY's modules: no block trains at
  # its full budget here unnoticed.
  modules = set(re.findall(r'python -m ([\w.]+)', '\n'.join(blocks)))
  trains = {'launch.run', 'launch.pretrain', 'launch.sources_quality'}
  assert trains <= modules
  assert modules - trains <= {'launch.report', 'launch.leaderboard',
                              'launch.input_rules', 'pytest'}, modules


@pytest.mark.parametrize('path', [p for p in FILES if sh_blocks(p)], ids=_rel)
def test_every_shell_block_runs_from_a_users_folder(path, ran):
  results, _ = ran
  proc = results[path]
  assert proc.returncode == 0, (
      f'{_rel(path)}: exit {proc.returncode}\n{proc.stdout[-1500:]}\n'
      f'{proc.stderr[-3000:]}')
  assert 'Traceback' not in proc.stderr, proc.stderr[-3000:]


def test_the_docs_commands_leave_the_shipped_files_alone(ran):
  _, unchanged = ran
  assert unchanged
