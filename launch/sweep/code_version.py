"""The code a run was trained with, named so that other code gets another
name: a checkpoint of other code is set aside (`resume.read`), and every
record says what made it.

- A git checkout: its commit, then, where the tree differs from it,
  `+dirty.<digest>` of the tracked diff and of the untracked Python files
  (`git ls-files --others --exclude-standard`): two different edits get
  two names, and a plug-in kept untracked in the clone counts.
- An installed package (no checkout): `hetero-suite <version>+<digest>` of
  its Python files, so that an edited install is not its release.
- A plug-in's modules (`--config.methods=mymod:MyAgent`, a network
  `mynet:DeepSets`), wherever they live: `+plugins.<digest>` of their
  files.

Each digest is the first 12 hex digits of a SHA-256.
"""

import functools
import hashlib
import importlib.metadata
import importlib.util
import os
import subprocess

# The repository root (or site-packages, for an installed package).
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
# The packages an installed hetero-suite consists of.
PACKAGES = ('agents', 'baselines', 'configs', 'hetero_suite', 'launch')


def _digest(items):
  """12 hex digits of the SHA-256 of (name, bytes) `items`, in order."""
  digest = hashlib.sha256()
  for name, data in items:
    digest.update(name.encode() + b'\0' + data + b'\0')
  return digest.hexdigest()[:12]


def _read(path):
  try:
    with open(path, 'rb') as f:
      return f.read()
  except OSError:
    return b''


def _git(root, *args):
  return subprocess.run(['git', '-C', root, *args], capture_output=True,
                        check=True, timeout=10).stdout


def _checkout(root):
  """`commit[+dirty.<digest>]` of the checkout at `root`; raises where
  `root` is none (or git is missing)."""
  top = _git(root, 'rev-parse', '--show-toplevel').decode().strip()
  if os.path.realpath(top) != os.path.realpath(root):
    # An installed package in a venv that lies inside some checkout.
    raise OSError(f'{root} is not the top of a checkout')
  commit = _git(root, 'rev-parse', '--short=12', 'HEAD').decode().strip()
  diff = _git(root, 'diff', '--binary', 'HEAD', '--')
  untracked = sorted(p for p in _git(
      root, 'ls-files', '--others', '--exclude-standard', '-z', '--',
      '*.py').decode().split('\0') if p)
  if not diff and not untracked:
    return commit
  items = [('diff', diff)] + [(p, _read(os.path.join(root, p)))
                              for p in untracked]
  return f'{commit}+dirty.{_digest(items)}'


def _installed(root):
  """`hetero-suite <version>+<digest>` of the installed packages' files."""
  try:
    version = importlib.metadata.version('hetero-suite')
  except importlib.metadata.PackageNotFoundError:
    version = 'unknown'
  files = []
  for package in PACKAGES:
    for folder, _, names in os.walk(os.path.join(root, package)):
      files += [os.path.join(folder, n) for n in names if n.endswith('.py')]
  items = [(os.path.relpath(p, root), _read(p)) for p in sorted(files)]
  return f'hetero-suite {version}+{_digest(items)}'


def module_files(import_paths):
  """The files of the modules named by `module:Attribute` import paths
  (None for a path that names no module file)."""
  out = []
  for path in import_paths:
    if ':' not in path:
      continue
    try:
      spec = importlib.util.find_spec(path.partition(':')[0])
    except (ImportError, ValueError):
      spec = None
    if spec is not None and spec.origin and os.path.isfile(spec.origin):
      out.append(os.path.abspath(spec.origin))
  return tuple(sorted(set(out)))


@functools.lru_cache(maxsize=16)
def code_version(plugins=(), root=ROOT):
  """The code's name (the module docstring): of the checkout at `root`,
  else of the installed packages, with `plugins` (module files) digested
  beside it. Cached: a process runs the code it imported
  at its start."""
  try:
    name = _checkout(root)
  except (OSError, subprocess.SubprocessError):
    name = _installed(root)
  if plugins:  # Wherever they live (a gitignored folder is in no diff).
    name += '+plugins.' + _digest((os.path.basename(p), _read(p))
                                  for p in plugins)
  return name
