"""Atomic writes leave the old file or the new one, never a partial one."""

import os

import pytest

from hetero_suite import atomic


def test_replaces_on_success_and_keeps_old_on_error(tmp_path):
  path = tmp_path / 'a.json'
  path.write_text('old')
  with atomic.atomic_open(str(path), 'w') as f:
    f.write('new')
  assert path.read_text() == 'new'
  with pytest.raises(RuntimeError):
    with atomic.atomic_open(str(path), 'w') as f:
      f.write('half')
      raise RuntimeError('crash')
  assert path.read_text() == 'new'
  assert os.listdir(tmp_path) == ['a.json']
  mode = os.stat(path).st_mode & 0o777
  umask = os.umask(0)
  os.umask(umask)
  assert mode == 0o666 & ~umask
  with pytest.raises(ValueError, match="'a'"):
    with atomic.atomic_open(str(path), 'a'):
      pass
