"""The transfer ladder: large inserts that PPO alone learns too slowly.

    python -m launch.run --config=configs/ladder.py

A harder tier than the paper's (issue #13). The paper's eight targets leave
a new agent no room: PPO ends them at 0.68-1.00 success. Here the targets
are 6- and 8-link inserts, on the paper's goals g and g'; the sources are
heterogeneous in two ways, the paper's 2-link reachers G1-G4 (no wall, other
arm) and 3- and 4-link inserts on the targets' own goals (the same wall,
another arm), so that the selection has a right answer to find: a smaller
insert on the same goal.

Chosen by measurement (README, "The transfer ladder"):
- targets: PPO (paper protocol, 5 runs) ends insert6 and insert8 at 0.15-0.37
  final-phase success at the paper's budget, and insert10 and reacher10 at
  0.00-0.02: those two are left out, as no witness below reaches them;
- budget and time limit: the paper's (1000 episodes of at most 2 s, 100
  control steps), so that the tier is comparable with the paper's and one
  sweep fits in the issue's 45 minutes on 2 cores;
- learnable: PPO under the GAE protocol with four times the budget is the
  witness (`baselines/ladder/witness.md`).
"""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'ladder'
  config.targets = 'insert6/g,insert6/g_prime,insert8/g,insert8/g_prime'
  config.sources = base.SOURCES + ',' + base.LADDER_SOURCES
  return config
