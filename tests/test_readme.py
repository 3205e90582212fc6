"""Every Python block of the README runs as written.

Blocks whose docstring opens with a file name (`\"\"\"my_agent.py: ...`) are
modules: they are written to that file, on `sys.path`. The others run in
order in one namespace, in a scratch folder, as a reader pasting them into
one session would. Long trainings are scaled down by the substitutions
below, and only those.
"""

import os
import re
import sys

import pytest

README = os.path.join(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))), 'README.md')

# Training budgets the README states for real use -> a few seconds here.
SCALE_DOWN = {'episodes=600': 'episodes=4', 'episodes=100': 'episodes=3'}


def _blocks():
  return re.findall(r'```python\n(.*?)```', open(README).read(), re.S)


def test_readme_has_the_blocks_it_promises():
  modules = [b for b in _blocks() if re.match(r'"""\w+\.py: ', b)]
  assert len(modules) >= 3 and len(_blocks()) - len(modules) >= 5


def test_every_python_block_runs(tmp_path, monkeypatch):
  pytest.importorskip('shimmy')
  monkeypatch.chdir(tmp_path)
  monkeypatch.syspath_prepend(str(tmp_path))
  namespace = {'__name__': 'readme'}
  for block in _blocks():
    match = re.match(r'"""(\w+\.py): ', block)
    if match:
      (tmp_path / match.group(1)).write_text(block)
      continue
    for long, short in SCALE_DOWN.items():
      block = block.replace(long, short)
    exec(compile(block, README, 'exec'), namespace)  # pylint: disable=exec-used
  for name in ('my_agent', 'kickstart', 'kick_config'):
    sys.modules.pop(name, None)
  # The blocks did what they say.
  assert namespace['source_vector'].shape == (9,)
  assert namespace['obs'].shape[-1] in (13,)
  assert (tmp_path / 'ppo_reacher3.pt').exists()
