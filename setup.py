"""Installs hetero-suite: the suite, the agents and the launcher."""

import glob
import os

import setuptools

HERE = os.path.dirname(os.path.abspath(__file__))

# The packages whose folders carry data (pretrained networks, scores, claims,
# diagnostics, ...) that the launcher reads from the installed copy.
DATA_PACKAGES = ('baselines', 'configs')


def _package_data(package):
  """Every file under `package`'s folder but bytecode, relative to it.

  Computed by walking the folder rather than listed by hand: a hand-written
  list of globs fell behind the tree each time a data folder was added (a
  wheel once shipped no baselines/modular/). Subfolders without an
  `__init__.py` are walked too, so they ship as data, `.py` files included.
  """
  root = os.path.join(HERE, package)
  found = []
  for folder, subfolders, files in os.walk(root):
    subfolders[:] = sorted(d for d in subfolders
                           if d != '__pycache__' and not d.startswith('.'))
    for name in sorted(files):
      if name.endswith(('.pyc', '.pyo')) or name.startswith('.'):
        continue
      relative = os.path.relpath(os.path.join(folder, name), root)
      # package_data takes globs: a name is escaped to match only itself.
      found.append(glob.escape(relative.replace(os.sep, '/')))
  return found


setuptools.setup(
    name='hetero-suite',
    version='0.1.0',
    description=('A dm_control benchmark suite for transfer RL across tasks '
                 'with heterogeneous state and action spaces.'),
    packages=setuptools.find_packages(include=['hetero_suite', 'hetero_suite.*',
                                               'configs', 'baselines',
                                               'agents', 'agents.*',
                                               'launch', 'launch.*']),
    package_data={package: _package_data(package)
                  for package in DATA_PACKAGES},
    python_requires='>=3.10',
    install_requires=[
        'dm-control>=1.0.52',
        'mujoco>=4.0.1',
        'numpy',
        'absl-py',
        'ml-collections',
        'lxml',
        'imageio',
        'torch>=2.13.0',
        'scipy',
        'matplotlib',
        'tqdm',
    ],
    extras_require={
        # pytest-xdist: the suite runs on every core (pytest.ini).
        'test': ['pytest==9.2.0', 'pytest-xdist==3.9.0', 'ruff==0.17.7',
                 'shimmy==2.0.1',
                 'gymnasium==1.4.0',
                 'imageio-ffmpeg==0.8.2', 'tensorboard==2.22.0'],
        'ray': ['ray==2.60.0', 'pyarrow==25.0.1'],
        'gym': ['shimmy==2.0.1', 'gymnasium==1.4.0'],
        # --config.tensorboard=True (launch/sweep/tensorboard_log.py).
        'tensorboard': ['tensorboard==2.22.0'],
    },
)
