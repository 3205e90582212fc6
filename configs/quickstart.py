"""A one-minute first run: PPO and the paper's method on one target.

    python -m launch.run --config=configs/quickstart.py

reacher3/g (a 3-link reacher whose goal is G1's) with the reacher2 G1-G4
sources: PPO and apgt_a0.5 (the paper's method, transfer weight 0.5), five
runs each (the fewest a verdict takes, `launch.scoring.stats.MIN_RUNS`), 300
episodes per run instead of the paper's 1000: the early phase, where the
paper's transfer helps most. It writes `workdir/quickstart/report.md` and
`curves.png`.
"""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'quickstart'
  config.targets = 'reacher3/g'
  config.methods = 'ppo,apgt_a0.5'
  config.num_seeds = 5
  config.episodes = 300
  return config
