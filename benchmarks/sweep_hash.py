"""Prints the SHA-256 of a short sweep's numbers (ppo, apgt_a0.5, ptf).

    python -m benchmarks.sweep_hash [--workdir=/tmp/sweep_hash]

A refactor that should change no number must leave it unchanged: every
run's returns, successes, lengths, env steps and per-update selections are
hashed, nothing that depends on the clock, the code version or the path.
"""

import glob
import hashlib
import json
import os
import shutil
import sys
import tempfile

os.environ.setdefault('MUJOCO_GL', 'egl')

from configs import reacher3  # noqa: E402
from launch.sweep import driver as sweep  # noqa: E402

NUMBERS = ('target', 'method', 'seeds', 'episodes', 'returns', 'success',
           'lengths', 'env_steps', 'updates')


def main():
  workdir = tempfile.mkdtemp(prefix='sweep_hash-')
  try:
    config = reacher3.get_config()
    config.targets = 'reacher3/g'
    config.methods = 'ppo,apgt_a0.5,ptf'
    config.num_seeds = 2
    config.episodes = 40
    config.num_workers = 1
    sweep.run(config, workdir, command='sweep_hash')
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
      with open(path) as f:
        record = json.load(f)
      digest.update(json.dumps({k: record[k] for k in NUMBERS},
                               sort_keys=True).encode())
    print(digest.hexdigest())
  finally:
    shutil.rmtree(workdir, ignore_errors=True)


if __name__ == '__main__':
  sys.exit(main())
