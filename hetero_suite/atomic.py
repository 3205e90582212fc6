"""Atomic file writes: a reader sees the old file or the new one, never half.

Used for rollouts, checkpoints and sweep records, so that a crash or an
interrupt never leaves a truncated file behind.
"""

import contextlib
import os
import tempfile


@contextlib.contextmanager
def atomic_open(path, mode='wb'):
  """Opens a temporary file beside `path`; renames it onto `path` on success.

  On an exception the temporary file is removed and `path` is untouched.
  The file gets the permissions a plain `open()` would give it.

  Args:
    path: the destination; its directory must exist.
    mode: 'wb' or 'w'.
  """
  if mode not in ('wb', 'w'):
    raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}.")
  directory = os.path.dirname(os.path.abspath(path))
  suffix = os.path.splitext(path)[1]
  fd, tmp = tempfile.mkstemp(prefix='.tmp-', suffix=suffix, dir=directory)
  os.close(fd)
  try:
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600.
    with open(tmp, mode) as f:  # `f.name` is the temporary path.
      yield f
      f.flush()
      os.fsync(f.fileno())
    os.replace(tmp, path)
  except BaseException:
    if os.path.exists(tmp):
      os.unlink(tmp)
    raise

