"""The tiers' targets as plain data, readable without torch (the board and
the claims read them; `configs/ladder.py` trains them)."""

# The transfer ladder (`configs/ladder.py` says why these): 5- and 6-link
# inserts on the paper's goals g and g'.
LADDER_TARGETS = ('insert5/g', 'insert5/g_prime', 'insert6/g',
                  'insert6/g_prime')
