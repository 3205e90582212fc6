"""The shipped configs and data by the names the docs use, from any folder.

The docs' commands name shipped files relative to the repository root
(`configs/reacher3.py`, `baselines/input_rules`, `baselines/scores/...`).
Run from another folder, such a path names nothing under the current one;
it then means the installed package's file, so the commands work anywhere.
A path that exists under the current folder always wins.
"""

import os

import baselines
import configs

# The folders beside launch/ whose files the docs name by relative path.
ROOTS = {'baselines': os.path.dirname(os.path.abspath(baselines.__file__)),
         'configs': os.path.dirname(os.path.abspath(configs.__file__))}
# The pretrained modular networks, with their `models.json`.
PRETRAINED_DIR = os.path.join(ROOTS['baselines'], 'modular')


def resolve(path):
  """`path`, or the installed package's file of that name when `path` is a
  relative `baselines/...` or `configs/...` path that does not exist here
  but does there. Anything else comes back as given."""
  if not path or os.path.isabs(path) or os.path.exists(path):
    return path
  head, _, rest = os.path.normpath(path).partition(os.sep)
  if head in ROOTS:
    shipped = os.path.join(ROOTS[head], rest)
    if os.path.exists(shipped):
      return shipped
  return path


def missing(path, what='file or folder'):
  """One line naming a path that exists nowhere: not under the current
  folder and, for a shipped name, not in the installed package either."""
  message = f'no such {what}: {path} (not under {os.getcwd()}'
  head = os.path.normpath(path).partition(os.sep)[0]
  if not os.path.isabs(path) and head in ROOTS:
    message += f', nor in the shipped {ROOTS[head]}'
  return message + ')'


def config_names():
  """The shipped experiment configs (those with a `get_config`), by name."""
  names = []
  for name in sorted(os.listdir(ROOTS['configs'])):
    if name.endswith('.py') and not name.startswith('_'):
      with open(os.path.join(ROOTS['configs'], name)) as f:
        if 'def get_config' in f.read():
          names.append(name[:-len('.py')])
  return names


def inputs(paths, what='workdir or file'):
  """Each input path `resolve`d; a `ref:NAME` stays for the caller.

  Raises:
    ValueError: naming the first path that exists nowhere (one line).
  """
  out = []
  for path in paths:
    if not path.startswith('ref:'):
      path = resolve(path)
      if not os.path.exists(path):
        raise ValueError(missing(path, what))
    out.append(path)
  return out
