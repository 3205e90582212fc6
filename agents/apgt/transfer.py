"""Knowledge transfer (Sec. III-C, Algorithm 3, eqs. 11-13)."""

import numpy as np

from agents.ppo import learning


def total_advantage(source_advantage, target_advantage, alpha):
  """A_total = alpha A_S + (1 - alpha) A_T (eq. 13)."""
  if not 0.0 <= alpha <= 1.0:
    raise ValueError(f'alpha must be in [0, 1], got {alpha}.')
  return (alpha * np.asarray(source_advantage)
          + (1.0 - alpha) * np.asarray(target_advantage))


def transfer_advantages(rollout, source_values, source_next_values, alpha,
                        gamma, gae_lambda, mode='gae'):
  """The actor's advantages and the critic's returns of one rollout.

  A_T = r + gamma V_T(s') - V_T(s) (eq. 11) and A_S = r + gamma V_S(s') -
  V_S(s) (eq. 12, the selected source's critic on reconstructed states, the
  target's own reward); both bootstrap a truncation from the final
  observation and stop at a termination, as PPO (`learning.td_errors`).

  Args:
    rollout: the target's `agents.ppo.agent.Rollout`; its `rewards`,
      `values` and `next_values` (V_T), `terminated` and `truncated` are
      read, [T, ...].
    source_values, source_next_values: V_S(s) and V_S(s') [T, ...].
    alpha: transfer weight of eq. (13).
    gamma, gae_lambda: as PPO.
    mode: 'one_step', the paper's literal form: the advantage is eq. (13)
      on the one-step advantages; or 'gae' (default): eq. (13) blends the
      TD errors, and GAE(lambda) runs over the blend, so that alpha = 0 is
      exactly PPO.

  Returns:
    (advantages, returns) [T, ...]; the returns are PPO's GAE returns of
    the target critic (the critic is trained as PPO's, eq. 15).
  """
  if mode not in ('gae', 'one_step'):
    raise ValueError(f"advantage mode must be 'gae' or 'one_step', got "
                     f'{mode!r}.')
  r = rollout
  a_target = learning.td_errors(r.rewards, r.values, r.next_values,
                                r.terminated, gamma)   # eq. (11)
  a_source = learning.td_errors(r.rewards, source_values, source_next_values,
                                r.terminated, gamma)   # eq. (12)
  blended = total_advantage(a_source, a_target, alpha)  # eq. (13)
  _, returns = learning.gae_from_deltas(a_target, r.terminated, r.truncated,
                                        gamma, gae_lambda, r.values)
  if mode == 'one_step':
    return blended, returns
  advantages, _ = learning.gae_from_deltas(blended, r.terminated, r.truncated,
                                           gamma, gae_lambda, r.values)
  return advantages, returns
