"""The transfer ladder: 5- and 6-link inserts that PPO alone learns too slowly.

    python -m launch.run --config=configs/ladder.py

A harder tier than the paper's: on the paper's eight targets PPO alone
ends near the top, which leaves a new agent little room. Here the
targets are 5- and 6-link inserts on the paper's goals g and g'. The sources
are heterogeneous in two ways: the paper's 2-link reachers G1-G4 (no wall,
another arm) and 3- and 4-link inserts on the targets' own goals (the same
wall and goal, a smaller arm), so the selection has a right answer: a
smaller insert on the target's goal.

Each choice was made by measuring PPO alone (the search is committed in
`baselines/ladder/`; docs/ladder.md has its numbers):
- targets: the longest inserts that PPO is slow on at the paper's budget
  and that still have a learnability witness (PPO with a few times the
  budget reaches high deterministic success; longer arms plateau, and a
  learner that fails there would not show that it is slow);
- budget: 600 episodes, at which PPO is at most half-way on the easier rung
  (insert5), so both rungs leave room;
- time limit: the paper's 2 s (100 control steps), so a step means the same
  as on the paper's tier.
"""

from configs import base
from configs import tiers


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'ladder'
  config.targets = ','.join(tiers.LADDER_TARGETS)
  # The paper's reacher2 G1-G4, then insert3 and insert4 on g and g'.
  config.sources = base.SOURCES + ',' + base.LADDER_SOURCES
  config.episodes = 600
  return config
