"""A critic against the returns it predicts (`launch.sources_quality`):
returns-to-go, explained variance, RMSE and rank correlations."""

import warnings

import numpy as np
from scipy import stats


def returns_to_go(rewards, terminated, truncated, final_values, gamma):
  """Discounted returns-to-go along env trajectories, time first [T, ...].

  G_t = r_t + gamma * (0 if terminated_t; final_values_t if truncated_t;
  G_{t+1} otherwise), so episodes that follow each other in one env (after
  an auto-reset) stay apart. Steps of an episode that has not ended by T
  have no return: NaN.
  """
  rewards = np.asarray(rewards, dtype=np.float64)
  returns = np.full_like(rewards, np.nan)
  later = np.full(rewards.shape[1:], np.nan)
  for t in reversed(range(len(rewards))):
    # The critic's own target (eqs. 7, 15): nothing after a termination,
    # its V(final observation) after a truncation, else the episode's G.
    tail = np.where(terminated[t], 0.0,
                    np.where(truncated[t], final_values[t], later))
    returns[t] = later = rewards[t] + gamma * tail
  return returns


def explained_variance(returns, values):
  """1 - Var(G - V) / Var(G); NaN where the returns do not vary."""
  returns, values = np.asarray(returns), np.asarray(values)
  var = returns.var()
  return float(1.0 - (returns - values).var() / var) if var > 0 else np.nan


def rmse(returns, values):
  """Root mean squared error of V against G."""
  diff = np.asarray(returns) - np.asarray(values)
  return float(np.sqrt(np.mean(diff ** 2)))


def spearman(a, b):
  """Spearman's rank correlation; NaN where either side is constant."""
  with warnings.catch_warnings():
    warnings.simplefilter('ignore')  # scipy warns on a constant input.
    return float(stats.spearmanr(a, b)[0])


def summarise(per_run):
  """Mean, min and max over runs of the finite correlations (else None)."""
  valid = [r for r in per_run if np.isfinite(r)]
  mean, low, high = ((float(np.mean(valid)), min(valid), max(valid)) if valid
                     else (None, None, None))
  return {'spearman_mean': mean, 'spearman_min': low, 'spearman_max': high,
          'runs': len(per_run),
          'per_run': [r if np.isfinite(r) else None for r in per_run]}
