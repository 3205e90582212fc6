"""The paper's adaptive policy-gradient transfer agent (Sec. III, Alg. 1-3).

PPO (the same base as every method), with one step changed: before each
update (Alg. 1, lines 9-10)
1. the rollout's states enter a FIFO archive of the latest K target states
   (Alg. 2, line 2);
2. every source critic and the target critic evaluate the archive; the
   source whose min-max normalised V-sequence is nearest to the target's
   (eq. 10) is selected, per run (Alg. 2);
3. the selected source's critic gives the transferred advantage A_S
   (eq. 12) on reconstructed states with the target's reward, blended with
   the target's own A_T (eq. 11) as alpha A_S + (1 - alpha) A_T (eq. 13),
   the weight of the clipped policy gradient (eq. 14). The critic learns as
   PPO's (eq. 15).

With GAE (the default, `advantage='gae'`) eq. (13) blends the TD errors and
GAE runs over the blend, so alpha = 0 is exactly PPO; `advantage=
'one_step'` uses eq. (13) on the one-step advantages, the paper's literal
form.

On PPO's segments loop (the `authors` protocol) each run does the three
steps at its own updates, on its own segment: its states enter its own
archive, it selects its source there, and eq. (13) blends A_T and A_S of
the segment's n-step form (GAE with lambda = 1 over the blended TD errors:
alpha A_S + (1 - alpha) A_T, where A = the segment's discounted return,
bootstrapped by that critic's V(s') unless terminal, minus that critic's
V(s); both with the target's rewards).
"""

import dataclasses

import numpy as np

from agents import core
from agents.apgt import selection
from agents.apgt import transfer
from agents.ppo import PPO
from agents import sources as sources_lib
from hetero_suite import checks


@dataclasses.dataclass(frozen=True)
class APGTOptions:
  """The transfer agent's own settings.

  Attributes:
    alpha: transfer weight of eq. (13), in [0, 1].
    archive_size: K, the latest target states kept per run (Alg. 2).
    advantage: 'gae' or 'one_step' (see the module docstring).
    source_constants: how a source sees the target's values of the dims it
      never saw vary (`agents.sources.CONSTANT_INPUTS`): 'clip' (its own
      normaliser, as trained, which puts another goal on the +-10 clip;
      the default, `agents.sources.DEFAULT_CONSTANT_INPUTS`), 'mean' (at
      the value it was trained on) or 'centre' (minus its mean, unscaled).
  """

  alpha: float = 0.5
  archive_size: int = 1024
  advantage: str = 'gae'
  source_constants: str = sources_lib.DEFAULT_CONSTANT_INPUTS

  def __post_init__(self):
    if not 0.0 <= self.alpha <= 1.0:
      raise ValueError(f'alpha must be in [0, 1], got {self.alpha}.')
    checks.check_integer('archive_size', self.archive_size)
    if self.advantage not in ('gae', 'one_step'):
      raise ValueError(f"advantage must be 'gae' or 'one_step', got "
                       f'{self.advantage!r}.')
    sources_lib.check_constant_inputs(self.source_constants)


class APGT(PPO):
  """Adaptive policy-gradient transfer from heterogeneous sources."""

  # PPO's, and the selection's: the archive of Alg. 2 and each run's last
  # choice (the sources are frozen files, reloaded at construction).
  TRAIN_STATE = PPO.TRAIN_STATE + ('archive', '_selected', '_selection')

  def __init__(self, task, seeds, config=None, sources=(), options=None,
               alpha=None):
    """Builds PPO and loads the sources.

    Args:
      task: the target task (`agents.TaskInfo`).
      seeds: one seed per run.
      config: PPO's config.
      sources: `agents.sources.SourceModel`s for this task, or
        `(source_id, checkpoint_path)` pairs.
      options: `APGTOptions` or a mapping of its fields.
      alpha: overrides `options.alpha` (the method name's alpha).

    Raises:
      ValueError: for no sources, a bad option, or a source with a state
        dim the target lacks.
    """
    super().__init__(task, seeds, config)
    self.options = core.options_from(APGTOptions, options, alpha=alpha)
    self.sources = sources_lib.load_sources(
        sources, task, self.options.source_constants, agent='APGT')
    archive = (selection.RunArchive if self.config.loop == 'segments'
               else selection.Archive)
    self.archive = archive(self.num_seeds, task.obs_dim,
                           self.options.archive_size)
    # Each run's source: the last one it selected (segments loop).
    self._selected = np.zeros(self.num_seeds, dtype=np.int64)
    self._selection = None

  @property
  def source_ids(self):
    return [s.source_id for s in self.sources]

  def select_sources(self):
    """Alg. 2 on the archive: (selected [R], distances [N, R])."""
    archive = self.archive.states                                # [R, K, D]
    target_values = self.value(archive)                          # [R, K]
    source_values = np.stack([s.value(archive) for s in self.sources])
    return selection.select_source(source_values, target_values)

  def _source_values(self, rollout, selected):
    """V_S(s) and V_S(s') of the rollout under each run's selected source.

    Each run evaluates only the source it selected on the rollout: the
    transfer is O(1) in the number of sources (Sec. III-C); the selection
    itself evaluates every source, on the archive only.
    """
    values = np.zeros_like(rollout.values)
    next_values = np.zeros_like(rollout.values)
    for n, source in enumerate(self.sources):
      runs = np.flatnonzero(selected == n)
      if not len(runs):
        continue
      values[:, runs] = source.value(rollout.raw_obs[:, runs])
      nxt = np.empty_like(values[:, runs])
      nxt[:-1] = values[1:, runs]
      last = source.value(rollout.raw_next_obs[runs])
      if rollout.lengths is None:
        nxt[-1] = last
      else:  # V_S(s') after each run's own last step (segments loop).
        nxt[-1] = 0.0
        nxt[np.maximum(rollout.lengths[runs] - 1, 0),
            np.arange(len(runs))] = last
      truncated = rollout.truncated[:, runs]
      if truncated.any():
        final = np.nan_to_num(rollout.raw_final_obs[:, runs])
        nxt = np.where(truncated, source.value(final), nxt)
      next_values[:, runs] = nxt
    return values, next_values

  def _select_segments(self, rollout):
    """Alg. 2 for the runs that update, each on its own archive (segments
    loop): (selected [R], distances [N, R], NaN for the other runs)."""
    distances = np.full((len(self.sources), self.num_seeds), np.nan)
    for r in np.flatnonzero(rollout.updating):
      # Alg. 2, line 2: the segment's states (B = 1).
      self.archive.add(r, rollout.raw_obs[:rollout.lengths[r], r, 0])
      states = self.archive.of(r)
      target = self.value_of_runs(states[None], [r])             # [1, n]
      sources = np.stack([s.value(states) for s in self.sources])
      chosen, dist = selection.select_source(sources[:, None], target)
      self._selected[r], distances[:, r] = chosen[0], dist[:, 0]
    return self._selected.copy(), distances

  def advantages(self, rollout):
    cfg = self.config
    if rollout.lengths is not None:
      selected, distances = self._select_segments(rollout)
    else:
      # Alg. 2, line 2: the rollout's states, [T, R, B, D] -> [R, T * B, D].
      states = np.moveaxis(rollout.raw_obs, 0, 1)
      self.archive.add(states.reshape(self.num_seeds, -1, self.task.obs_dim))
      selected, distances = self.select_sources()
    self._selection = (selected, distances)
    source_values, source_next = self._source_values(rollout, selected)
    return transfer.transfer_advantages(
        rollout, source_values, source_next, self.options.alpha, cfg.gamma,
        cfg.gae_lambda, self.options.advantage)

  def update(self):
    metrics = super().update()
    if metrics is not None:
      selected, distances = self._selection
      metrics['selection/source'] = selected.astype(np.float64)
      for sid, d in zip(self.source_ids, distances, strict=True):
        metrics[f'selection/distance/{sid}'] = d
    return metrics
