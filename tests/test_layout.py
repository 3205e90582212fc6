"""The layout shows the architecture: `launch/*.py` holds the commands and
little else, imports run one way (docs/architecture.md), and no module of
launch/ grows past about 330 lines."""

import ast
import glob
import os
import subprocess
import sys

from tests.test_launch import ROOT

COMMANDS = {'run', 'report', 'leaderboard', 'claims', 'reproduce', 'pretrain',
            'input_rules', 'sources_quality', 'calibrate', 'evaluate',
            'watch'}
MAX_LINES = 330


def _imports(path):
  """Every module `path` imports, at any depth (dotted names)."""
  with open(path) as f:
    tree = ast.parse(f.read())
  out = set()
  for node in ast.walk(tree):
    if isinstance(node, ast.Import):
      out.update(a.name for a in node.names)
    elif isinstance(node, ast.ImportFrom) and node.module:
      out.add(node.module)
      out.update(f'{node.module}.{a.name}' for a in node.names)
  return out


def _modules(folder):
  return sorted(glob.glob(os.path.join(ROOT, folder, '**', '*.py'),
                          recursive=True))


def test_launch_holds_the_commands_and_two_rooms():
  top = {os.path.basename(p)[:-3]
         for p in glob.glob(os.path.join(ROOT, 'launch', '*.py'))}
  assert top == COMMANDS | {'__init__'}
  rooms = {os.path.basename(os.path.dirname(p))
           for p in glob.glob(os.path.join(ROOT, 'launch', '*', '__init__.py'))}
  assert rooms == {'sweep', 'scoring'}


def _offenders(folder, forbidden):
  bad = []
  for path in _modules(folder):
    for name in _imports(path):
      if any(name == f or name.startswith(f + '.') for f in forbidden):
        bad.append(f'{os.path.relpath(path, ROOT)} imports {name}')
  return bad


def test_no_package_imports_one_above_it():
  commands = [f'launch.{c}' for c in COMMANDS]
  assert _offenders('hetero_suite', ['agents', 'configs', 'launch',
                                     'baselines', 'torch']) == []
  assert _offenders('agents', ['configs', 'launch', 'baselines']) == []
  assert _offenders('launch/sweep', commands) == []
  # The one scoring module that reads a training default: the source-input
  # study compares each rule's PPO config with configs/base.py's.
  allowed = ['launch/scoring/input_rules.py imports agents.sources',
             'launch/scoring/input_rules.py imports agents.sources.'
             'CONSTANT_INPUTS']
  assert [o for o in _offenders('launch/scoring', commands + [
      'launch.sweep', 'agents', 'torch']) if o not in allowed] == []


def test_the_judging_commands_import_no_torch():
  # Seconds, not the ten that torch takes to import on a 2-core machine.
  code = ('import sys; import launch.leaderboard, launch.claims, '
          'launch.report; print(sorted(m for m in ("torch", "agents") '
          'if m in sys.modules))')
  out = subprocess.run([sys.executable, '-c', code], cwd=ROOT, check=True,
                       capture_output=True, text=True).stdout
  assert out.strip() == '[]'


def test_every_module_of_launch_stays_small():
  long = {os.path.relpath(p, ROOT): n for p in _modules('launch')
          if (n := sum(1 for _ in open(p))) > MAX_LINES}
  assert long == {}
