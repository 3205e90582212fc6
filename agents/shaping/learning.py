"""Potential-based shaping's pure functions (Ng, Harada and Russell 1999).

The shaped reward is r + w F with F = gamma phi(s') - phi(s): a shaping
of this form leaves the optimal policy unchanged (their Theorem 1), and
the shaped return of an episode differs from the unshaped one by
-w phi(s_0) alone, provided phi(s') = 0 at a terminal state. Here phi is
a source's critic V_S seen through the state correspondence, as for
transfer in Brys et al. (IJCAI 2015).
"""

import numpy as np


def next_potentials(phi, phi_after, phi_final, terminated, truncated):
  """phi(s_{t+1}) of every stored step, [T, ...].

  Args:
    phi: phi(s_t) of the rollout's states [T, ...].
    phi_after: phi of the observation after the rollout's last step [...].
    phi_final: phi of the ended episode's last observation, where
      `truncated` (any value elsewhere) [T, ...].
    terminated: [T, ...] bool; a terminal state: phi(s') = 0 (Ng et al.'s
      condition for the shaped return to stay the return plus a constant).
    truncated: [T, ...] bool; the time limit: s' is the final observation,
      not the next stored state (which begins the next episode).

  Returns:
    [T, ...]: the next stored state's phi within an episode, phi_after past
    the rollout's end, phi_final at a truncation and 0 at a termination.
  """
  phi = np.asarray(phi, dtype=np.float64)
  nxt = np.empty_like(phi)
  nxt[:-1] = phi[1:]
  nxt[-1] = phi_after
  nxt = np.where(truncated, phi_final, nxt)
  return np.where(terminated, 0.0, nxt)


def shaped_rewards(rewards, phi, phi_next, gamma, weight):
  """r + weight * (gamma phi(s') - phi(s)), elementwise [T, ...]."""
  return (np.asarray(rewards, dtype=np.float64)
          + weight * (gamma * np.asarray(phi_next) - np.asarray(phi)))
