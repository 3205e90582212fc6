"""The tiers' targets as plain data, readable without torch (the board and
the claims read them; `configs/ladder.py` trains them)."""

# The transfer ladder (`configs/ladder.py` says why these): 5- and 6-link
# inserts on the paper's goals g and g'.
LADDER_TARGETS = ('insert5/g', 'insert5/g_prime', 'insert6/g',
                  'insert6/g_prime')

# Each tier's time-to-threshold level (`launch.scoring.metrics`): the
# success a run's phase curve must reach. Chosen so that MLP PPO, the line
# every transfer row is read against, is neither always nor never censored,
# and the strong rows still have room to be faster: on the shipped scores,
# the share of runs whose curve ever reaches 0.7 on the paper tier is 0.71
# for ppo, 0.72 for apgt_a0.5, 0.91 for ppo_smp and 0.97 for
# modular_critic_smp; the ladder's inserts are harder, and at 0.3 the
# shares are 0.39, 0.60, 0.69 and 1.00. A tier of your own targets takes
# DEFAULT_THRESHOLD; `--threshold` overrides any of them.
THRESHOLDS = {'paper': 0.7, 'ladder': 0.3}
DEFAULT_THRESHOLD = 0.5


def threshold_of(tier):
  return THRESHOLDS.get(tier, DEFAULT_THRESHOLD)
