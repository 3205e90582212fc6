"""Where a sweep's mid-job checkpoints live: a directory, or a URI.

`config.checkpoint_dir` names it (`launch.sweep.resume`; by default
`<workdir>/resume`). Both kinds hold flat files by name, and a reader sees a
file's old content or its new one, never half:

- a local path is written with atomic renames (`hetero_suite.atomic`); on
  Ray it must be one that every node mounts (a shared file system), which
  the driver checks before any job starts (`launch.sweep.ray_executor`);
- a URI (`file://`, `s3://`, `gs://`: whatever `pyarrow.fs` opens, as Ray
  Train's and Tune's `storage_path`) is written through pyarrow, each file
  to a temporary name first and then moved onto its own: a rename on a
  file system, and on an object store a copy that publishes the whole
  object at once.

A store is picklable (a Ray task gets it with its job): it holds its
location only, and opens the file system where it is used.
"""

import os
import uuid

from hetero_suite import atomic

# The prefix of a write in progress (`hetero_suite.atomic`'s, for both).
PARTIAL_PREFIX = '.tmp-'


def is_uri(location):
  return '://' in str(location)


def open_store(location):
  """The store at `location`: a `Directory` for a path, an `ArrowStore` for
  a URI.

  Raises:
    ValueError: one line, for an empty location, a URI without pyarrow, or
      one pyarrow cannot open.
  """
  location = str(location or '').strip()
  if not location:
    raise ValueError('checkpoint_dir is empty; give a directory or a URI '
                     '(file://, s3://, gs://), or leave it unset for '
                     '<workdir>/resume.')
  if is_uri(location):
    store = ArrowStore(location)
    store.filesystem()  # Opened once here: a bad URI fails before a job.
    return store
  return Directory(location)


class Directory:
  """Files in a local directory (created on the first write)."""

  def __init__(self, path):
    self.location = os.path.abspath(os.path.expanduser(path))

  def _path(self, name):
    return os.path.join(self.location, name)

  def write(self, name, data):
    os.makedirs(self.location, exist_ok=True)
    with atomic.atomic_open(self._path(name), 'wb') as f:
      f.write(data)

  def read(self, name):
    """The file's bytes, or None where there is none."""
    try:
      with open(self._path(name), 'rb') as f:
        return f.read()
    except FileNotFoundError:
      return None

  def exists(self, name):
    return os.path.exists(self._path(name))

  def remove(self, name):
    try:
      os.remove(self._path(name))
    except FileNotFoundError:
      pass

  def names(self):
    """The files' names (writes in progress included)."""
    try:
      return sorted(n for n in os.listdir(self.location)
                    if os.path.isfile(self._path(n)))
    except FileNotFoundError:
      return []

  def describe(self, name):
    return self._path(name)


class ArrowStore:
  """Files under a URI, through `pyarrow.fs`."""

  def __init__(self, uri):
    self.location = uri.rstrip('/')
    self._fs = self._base = None

  def __getstate__(self):
    return {'location': self.location}

  def __setstate__(self, state):
    self.location = state['location']
    self._fs = self._base = None

  def filesystem(self):
    """(pyarrow file system, base path), opened on first use.

    Raises:
      ValueError: one line, without pyarrow or for a URI it cannot open.
    """
    if self._fs is None:
      try:
        from pyarrow import fs  # pylint: disable=import-outside-toplevel
      except ImportError:
        raise ValueError(
            f'checkpoint_dir {self.location} is a URI, which needs pyarrow: '
            "pip install -e '.[ray]' (or pip install pyarrow).") from None
      try:
        self._fs, self._base = fs.FileSystem.from_uri(self.location)
      except Exception as err:  # pylint: disable=broad-except
        # pyarrow's ArrowInvalid and OSError, for schemes it does not know
        # or cannot reach.
        first = (str(err).strip().splitlines() or [type(err).__name__])[0]
        raise ValueError(f'cannot open checkpoint_dir {self.location} '
                         f'({first}); valid: a directory, or a URI '
                         'pyarrow.fs opens (file://, s3://, gs://).'
                         ) from None
    return self._fs, self._base

  def _path(self, name):
    return f'{self.filesystem()[1]}/{name}'

  def write(self, name, data):
    fs, base = self.filesystem()
    fs.create_dir(base, recursive=True)
    partial = self._path(f'{PARTIAL_PREFIX}{uuid.uuid4().hex}-{name}')
    with fs.open_output_stream(partial) as f:
      f.write(data)
    fs.move(partial, self._path(name))

  def _info(self, name):
    return self.filesystem()[0].get_file_info(self._path(name))

  def read(self, name):
    from pyarrow import fs as pafs  # pylint: disable=import-outside-toplevel
    if self._info(name).type == pafs.FileType.NotFound:
      return None
    with self.filesystem()[0].open_input_stream(self._path(name)) as f:
      return f.read()

  def exists(self, name):
    from pyarrow import fs as pafs  # pylint: disable=import-outside-toplevel
    return self._info(name).type != pafs.FileType.NotFound

  def remove(self, name):
    if self.exists(name):
      self.filesystem()[0].delete_file(self._path(name))

  def names(self):
    from pyarrow import fs as pafs  # pylint: disable=import-outside-toplevel
    fs, base = self.filesystem()
    infos = fs.get_file_info(pafs.FileSelector(base, allow_not_found=True))
    return sorted(i.base_name for i in infos if i.type == pafs.FileType.File)

  def describe(self, name):
    return f'{self.location}/{name}'
