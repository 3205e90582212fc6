"""Transfer measured as the field measures it, per run, from its five phases.

Taylor & Stone ("Transfer Learning for Reinforcement Learning Domains: A
Survey", JMLR 2009, Sec. 2.1) name five measures of transfer; Continual
World (Wolczyk et al., NeurIPS 2021) adds forward transfer. Each is read
here from a run's five phases of success (`results.NUM_PHASES`: the mean
success over each fifth of its episodes), which every result the suite has
shipped holds, so no reference sweep is rerun for them:

- jumpstart: the first phase (the start);
- final: the last phase (the asymptote, as the board ranked until now);
- area: the mean of the five phases, the area under the success curve over
  the budget, in [0, 1] (Taylor & Stone's total reward, normalised);
- time to threshold: the fraction of the budget at which the run's curve,
  interpolated between the phases' midpoints, first reaches a threshold;
  censored at the whole budget (1.0) for a run that never reaches it;
- transfer ratio: a row's aggregate area over that of PPO on the same
  network;
- forward transfer: (A - A_ref) / (1 - A_ref), A the area (Continual
  World's normalised area between the curves).

The first four are per-run scores (aggregated with rliable's IQM, as the
board aggregates final success); the last two are ratios of aggregates.
"""

import numpy as np

from launch.scoring import results as results_lib
from launch.scoring import stats


# The per-run metrics, and the ones a board can rank by.
METRICS = ('area', 'jumpstart', 'final', 'time_to_threshold')
RANK_BY = METRICS
DEFAULT_RANK_BY = 'area'
# Time to threshold: less is better (the run got there sooner).
LOWER_IS_BETTER = frozenset({'time_to_threshold'})
# The ratios to PPO on the same network.
RATIOS = ('transfer_ratio', 'forward_transfer')

# A phase's middle, as a fraction of the budget: 0.1, 0.3, ..., 0.9.
MIDPOINTS = (np.arange(results_lib.NUM_PHASES) + 0.5) / results_lib.NUM_PHASES


def check_rank_by(rank_by):
  """Raises ValueError unless `rank_by` is one of `RANK_BY`."""
  if rank_by not in RANK_BY:
    raise ValueError(f'Unknown rank_by {rank_by!r}; valid: '
                     f'{", ".join(RANK_BY)}.')
  return rank_by


def check_threshold(threshold):
  """Raises ValueError unless 0 < `threshold` < 1 (a success rate: at 0
  every run starts there, and 1 is a rate few runs hold over a phase)."""
  try:
    value = float(threshold)
  except (TypeError, ValueError):
    value = float('nan')
  if not 0 < value < 1:
    raise ValueError(f'Threshold {threshold!r} is not a success rate '
                     'strictly between 0 and 1 (valid: 0 < threshold < 1, '
                     'e.g. 0.7).')
  return value


def better(metric, a, b):
  """Whether value `a` of `metric` is better than `b`."""
  return a < b if metric in LOWER_IS_BETTER else a > b


def phase_matrix(entry):
  """[runs, 5]: each run's success in each phase of a result entry; None
  for an entry without per-run phases (a report made before they were
  kept)."""
  per_run = entry.get('phases', {}).get('success_per_run')
  if per_run is None:
    return None
  return np.asarray(per_run, dtype=np.float64).reshape(-1, results_lib.NUM_PHASES)


def time_to_threshold(phases, threshold):
  """Per run of `phases` [runs, 5]: (the fraction of the budget at which
  its success curve first reaches `threshold`, whether it ever does).

  The curve is the phases' means at their midpoints (0.1, 0.3, ..., 0.9 of
  the budget), linear between them: a run whose phase k is below the
  threshold and whose phase k+1 is at or above it reaches it at
  m_k + 0.2 (thr - p_k) / (p_{k+1} - p_k). A run already there in the first
  phase reaches it at 0.1, where its curve begins (what came before is not
  recorded). A run that never reaches it is censored at the whole budget,
  1.0: it took at least that long.
  """
  phases = np.atleast_2d(np.asarray(phases, dtype=np.float64))
  above = phases >= threshold
  reached = above.any(1)
  out = np.ones(len(phases))
  for r in np.flatnonzero(reached):
    k = int(np.argmax(above[r]))
    if k == 0:
      out[r] = MIDPOINTS[0]
      continue
    lo, hi = phases[r, k - 1], phases[r, k]
    out[r] = MIDPOINTS[k - 1] + (threshold - lo) / (hi - lo) * (
        MIDPOINTS[k] - MIDPOINTS[k - 1])
  return out, reached


def per_run(phases, threshold, final=None):
  """{metric: [runs]} of one target's runs, from `phases` [runs, 5].

  `final`, where given, is the entry's own per-run final success (equal to
  the last phase, kept as the board has always read it)."""
  phases = np.asarray(phases, dtype=np.float64)
  ttt, _ = time_to_threshold(phases, threshold)
  return {'area': phases.mean(1),
          'jumpstart': phases[:, 0],
          'final': (phases[:, -1] if final is None
                    else np.asarray(final, dtype=np.float64)),
          'time_to_threshold': ttt}


def reached_share(phases_by_task, threshold):
  """The share of runs, over all tasks pooled, that reach `threshold`."""
  return float(np.mean(np.concatenate(
      [time_to_threshold(p, threshold)[1] for p in phases_by_task])))


def _interval(values, undefined, confidence=0.95):
  """The percentile interval of bootstrap `values`, a resample's 0 / 0
  read as `undefined` (+inf or -inf: the unbounded side); an end that is
  not finite is None."""
  values = np.where(np.isnan(values), undefined, values)
  lo, hi = stats.percentile_interval(values, confidence)
  return (lo if np.isfinite(lo) else None), (hi if np.isfinite(hi) else None)


def ratios(area_by_task, reference_by_task, paired, reps=stats.REPS, seed=0,
           confidence=0.95):
  """{transfer_ratio, forward_transfer} of a row against its reference
  (PPO on the same network), each [point, lo, hi], from their areas.

  transfer ratio = A / A_ref and forward transfer = (A - A_ref) /
  (1 - A_ref), A the aggregate IQM of the runs' areas (Continual World
  computes it per task from mean curves; here from the board's aggregate,
  so that it is read like every other column). The interval comes from the
  same stratified resamples as `stats.aggregate_iqm`'s: paired (the same
  run indices for both) where the runs share seeds, else the reference's
  drawn apart (seed + 1). A point whose reference is 0 (for the ratio) or
  1 (forward transfer) is undefined: None. An interval end that some
  resample leaves unbounded is None.
  """
  a_groups = stats.task_arrays(area_by_task)
  r_groups = stats.task_arrays(reference_by_task)
  a_point = stats.iqm(np.concatenate(a_groups))
  r_point = stats.iqm(np.concatenate(r_groups))
  a_boot = stats.bootstrap_iqms(a_groups, reps, seed)
  r_boot = stats.bootstrap_iqms(r_groups, reps, seed if paired else seed + 1)
  out = {}
  with np.errstate(divide='ignore', invalid='ignore'):
    # A ratio over a resampled reference of 0 is unbounded above; forward
    # transfer over one of 1 (never above 1: A <= 1) unbounded below.
    for name, point, boot, side in (
        ('transfer_ratio', a_point / r_point if r_point else None,
         a_boot / r_boot, np.inf),
        ('forward_transfer', (a_point - r_point) / (1 - r_point)
         if r_point != 1 else None, (a_boot - r_boot) / (1 - r_boot),
         -np.inf)):
      out[name] = (None if point is None else
                   [float(point), *_interval(boot, side, confidence)])
  return out


def iqm_curve(phases_by_task, reps=stats.REPS, seed=0):
  """[5] of [IQM, lo, hi]: the aggregate IQM of success in each phase over
  all tasks' runs, with its stratified-bootstrap interval (the board's
  learning curves)."""
  return [list(stats.aggregate_iqm([np.asarray(p)[:, k] for p in phases_by_task],
                                   reps=reps, seed=seed))
          for k in range(results_lib.NUM_PHASES)]
