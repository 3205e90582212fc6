"""The transfer ladder: 5- and 6-link inserts that PPO alone learns too slowly.

    python -m launch.run --config=configs/ladder.py

A harder tier than the paper's (issue #13). On the paper's eight targets PPO
ends at 0.59-0.94 success under the paper protocol (0.81-1.00 under GAE),
which leaves a new agent little room. Here the
targets are 5- and 6-link inserts on the paper's goals g and g'. The sources
are heterogeneous in two ways: the paper's 2-link reachers G1-G4 (no wall,
another arm) and 3- and 4-link inserts on the targets' own goals (the same
wall and goal, a smaller arm), so the selection has a right answer: a
smaller insert on the target's goal.

Each choice was measured (PPO, 5 runs, 20 for the reference scores; the
measurements are in `baselines/ladder/`, the README's "The transfer
ladder" says how):
- targets: at the paper's budget (1000 episodes) PPO under the paper
  protocol ends insert5 at 0.50-0.56 final-phase success, insert6 at 0.37,
  insert7 at 0.26-0.32, insert8 at 0.14, insert10 and reacher10 at
  0.00-0.02. Only insert5 and insert6 have a learnability witness: PPO under
  the GAE protocol with 4000 episodes reaches 0.82-0.91 deterministic
  success on them, but only 0.59-0.70 on insert7 and insert8, which
  plateau (a learner that fails there would not show that it is slow);
- budget: 600 episodes, the budget at which PPO is at most half-way on the
  easier rung (insert5), so both rungs leave room; the witness's 4000
  episodes are 6.7 times it;
- time limit: the paper's 2 s (100 control steps), so a step means the same
  as on the paper's tier.
"""

from configs import base


def get_config(protocol=base.protocols.DEFAULT):
  config = base.get_config(protocol)
  config.name = 'ladder'
  config.targets = 'insert5/g,insert5/g_prime,insert6/g,insert6/g_prime'
  # The paper's reacher2 G1-G4, then insert3 and insert4 on g and g'.
  config.sources = base.SOURCES + ',' + base.LADDER_SOURCES
  config.episodes = 600
  return config
