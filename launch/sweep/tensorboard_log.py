"""TensorBoard event files of a sweep's runs, with `--config.tensorboard=True`.

An extra (`pip install -e '.[tensorboard]'`): this module imports the
tensorboard package only when a job writes events, so the launcher runs
without it; a sweep asked for events without it stops before it writes
anything (`check`).

Layout, one event-file directory per run, so that `tensorboard --logdir
WORKDIR/tensorboard` draws each run as a line:

    WORKDIR/tensorboard/<target>/<method>/seed_<seed>/events.out.tfevents.*

e.g. `tensorboard/reacher3_g/apgt_a0.5/seed_0` (the target's `/` and an
import path's `:` replaced, as in the job keys). A run is keyed by its
target, method and seed, not by its job: how the runs are batched into
jobs (`seeds_per_job`, a resume) changes no run's folder.

Tags (each run's own steps, counted from 1):
- `episode/return`, `episode/success` (0 or 1): at step k, the run's k-th
  learning episode, the values of its record (`runs/<job>.json`'s
  `returns` and `success`; with `budget_unit` 'updates', the record's
  entry k, the episode during which update k came).
- Per update, at step n, the run's n-th update: every per-run metric the
  agent's `update` returned, under its own name (`losses/policy`,
  `losses/value`, `losses/entropy`, `losses/approx_kl`, ...: the per-run
  keys of `metrics/<job>.jsonl`); for a method that selects a source,
  `selection/source` (its index in the record's `sources`) and
  `selection/share/<source id>` (the share of the update's choices that
  went to each source: 0 or 1 for APGT's one selection, option-choice
  shares for PTF). Updates of a run that already has its budget (frozen:
  it no longer learns) are left out, as the record leaves out their
  selections.

Writing costs training next to nothing: the callbacks append numbers to a
list, and the list goes to the writers every `FLUSH_SECONDS` (so a running
sweep shows in TensorBoard within about that) and when the job ends; a
number costs about 0.1 ms (measured on a loaded 2-core machine), an update
of 20 APGT runs (16 numbers each) some 35 ms, against the seconds the update
and its rollout take.
"""

import importlib
import math
import os
import shutil
import time

import numpy as np

SUBDIR = 'tensorboard'
INSTALL = "pip install -e '.[tensorboard]'"
# How often a job's buffered scalars are written out while it trains.
FLUSH_SECONDS = 30.0


def logdir(workdir):
  """The folder to give `tensorboard --logdir`."""
  return os.path.join(workdir, SUBDIR)


def run_logdir(workdir, target, method, seed):
  """The event-file directory of one run (see the module's layout)."""
  return os.path.join(logdir(workdir), target.replace('/', '_'),
                      method.replace(':', '-'), f'seed_{seed}')


def check(launcher='local'):
  """Raises ValueError, one line, where a sweep cannot write its events.

  Args:
    launcher: the sweep's launcher: the events are written by the local
      workers (a Ray task may run on another machine, away from the
      workdir, and is handed none).
  """
  if launcher != 'local':
    raise ValueError('--config.tensorboard=True writes its events from local '
                     'workers only; use --launcher=local (Ray tasks may run '
                     'on machines without the workdir).')
  try:
    # What the jobs will import: torch's writer needs the tensorboard package.
    importlib.import_module('torch.utils.tensorboard')
  except ImportError:
    raise ValueError('--config.tensorboard=True needs TensorBoard: '
                     f'{INSTALL}') from None


def clear_runs(workdir, job):
  """Removes the event files of `job`'s runs, if any.

  A job that is redone (its sweep was interrupted) trains its runs from the
  start, so the events of the earlier try would draw a second, partial
  curve over the new one.
  """
  for seed in job.seeds:
    shutil.rmtree(run_logdir(workdir, job.target, job.method, seed),
                  ignore_errors=True)


def _selection_counts(metrics, num_runs, num_sources):
  """[R, S] choices per run and source at this update, or None where the
  method selects no source."""
  if 'selection/counts' in metrics:
    return np.asarray(metrics['selection/counts'], dtype=float)
  if 'selection/source' in metrics and num_sources:
    selected = np.asarray(metrics['selection/source']).astype(int)
    counts = np.zeros((num_runs, num_sources))
    counts[np.arange(num_runs), selected] = 1
    return counts
  return None


class JobWriter:
  """A job's event files, one writer per run; `close` it (in a `finally`).

  Args:
    workdir: the sweep's workdir.
    job: a `launch.sweep.experiment.Job`.
    budget: the runs' budget (`config.episodes`).
    budget_unit: 'episodes' or 'updates' (`config.budget_unit`).
    counters: `counters()` of the writer of an interrupted try whose
      events are kept (a job resumed from its checkpoint), or None to start
      the runs' events afresh.
    flush_seconds: how often the buffered scalars are written out (inf:
      only at `flush`, which a checkpointed job calls at each checkpoint).
  """

  def __init__(self, workdir, job, budget, budget_unit='episodes',
               counters=None, flush_seconds=FLUSH_SECONDS):
    # Here, not at the top: the package works without the extra.
    from torch.utils.tensorboard import SummaryWriter  # pylint: disable=import-outside-toplevel
    if counters is None:
      clear_runs(workdir, job)
    self._budget = budget
    self._budget_unit = budget_unit
    self._source_ids = [source_id for source_id, _ in job.sources]
    self._flush_seconds = flush_seconds
    num_runs = len(job.seeds)
    # The writer's own queue is made long enough that adding a burst of
    # buffered scalars does not wait on its thread at every event.
    self._writers = [
        SummaryWriter(run_logdir(workdir, job.target, job.method, seed),
                      max_queue=1000, flush_secs=(
                          flush_seconds if math.isfinite(flush_seconds)
                          else FLUSH_SECONDS))
        for seed in job.seeds]
    # Per run: (tag, value, step, wall time) not yet handed to its writer.
    self._pending = [[] for _ in range(num_runs)]
    self._episodes = np.zeros(num_runs, dtype=np.int64)
    self._updates = np.zeros(num_runs, dtype=np.int64)
    if counters is not None:
      self._episodes[:] = counters['episodes']
      self._updates[:] = counters['updates']
    self._last_flush = time.monotonic()

  def counters(self):
    """Each run's episodes and updates written so far (a checkpoint's)."""
    return {'episodes': self._episodes.copy(),
            'updates': self._updates.copy()}

  def episodes(self, runs, returns, success):
    """As `agents.loop.train`'s `on_episodes`: the learning episodes that
    just ended, each run's in their order."""
    now = time.time()
    for r, value, ok in zip(runs, returns, success, strict=True):
      self._episodes[r] += 1
      step = int(self._episodes[r])
      self._pending[r] += [('episode/return', float(value), step, now),
                           ('episode/success', float(ok), step, now)]
    self._maybe_flush()

  def update(self, metrics, episodes_done):
    """As `agents.loop.train`'s `on_update`, for the runs that learned."""
    num_runs = len(self._writers)
    learning = np.asarray(episodes_done) < self._budget
    if 'updated' in metrics:  # The segments loop: only some runs updated.
      learning &= np.asarray(metrics['updated']) > 0
    if self._budget_unit == 'updates':
      # Frozen at its budget of updates, though its episode has not ended.
      learning &= self._updates < self._budget
    self._updates += learning
    counts = _selection_counts(metrics, num_runs, len(self._source_ids))
    per_run = {tag: np.asarray(value, dtype=float)
               for tag, value in metrics.items()
               if tag not in ('updated', 'selection/counts',
                              'selection/source')
               and np.shape(value) == (num_runs,)}
    now = time.time()
    for r in np.flatnonzero(learning):
      step = int(self._updates[r])
      pending = self._pending[r]
      pending += [(tag, float(value[r]), step, now)
                  for tag, value in per_run.items()]
      if counts is not None and counts[r].sum() > 0:
        # PTF counts its option choices since the last update: a run that
        # made none has no selection to show.
        pending.append(('selection/source', float(counts[r].argmax()), step,
                        now))
        shares = counts[r] / counts[r].sum()
        pending += [(f'selection/share/{source_id}', float(share), step, now)
                    for source_id, share in zip(self._source_ids, shares,
                                                strict=True)]
    self._maybe_flush()

  def _maybe_flush(self):
    if time.monotonic() - self._last_flush >= self._flush_seconds:
      self.flush()

  def flush(self):
    """Writes every buffered scalar to its run's event file."""
    for writer, pending in zip(self._writers, self._pending, strict=True):
      for tag, value, step, wall_time in pending:
        writer.add_scalar(tag, value, step, walltime=wall_time)
      pending.clear()
      writer.flush()
    self._last_flush = time.monotonic()

  def close(self):
    """Flushes, then closes every writer (each, even if one fails)."""
    try:
      self.flush()
    finally:
      error = None
      for writer in self._writers:
        try:
          writer.close()
        except Exception as err:  # pylint: disable=broad-except
          error = error or err  # The others still get closed.
      if error is not None:
        raise error
