"""Where a sweep's jobs run: in this process or on local worker processes
(on Ray: `launch.sweep.ray_executor`); and how a sweep stops on Ctrl-C or
SIGTERM.

Every executor takes the jobs, the plain config and a `finished(job,
record, checkpoint)` callback that the driver calls, in this process, as
each job ends (the sweep writes the job's files there). A job that raises
stops the sweep with `JobFailed`; the jobs that ended before it are kept.

Interrupts: a terminal's Ctrl-C sends SIGINT to the driver and its workers
at once, and a batch scheduler sends SIGTERM. Workers ignore both (they are
started with the signals blocked, and ignore them before unblocking, so not
even their start-up sees one); the driver turns either into `Interrupted`,
kills its workers and leaves. A worker writes nothing itself, so a killed
one leaves no half-written file: the driver writes each finished job
atomically.
"""

import concurrent.futures
import contextlib
import multiprocessing
import os
import signal
import threading
import time

from launch.sweep import jobs as jobs_lib

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(BaseException):
  """The sweep got SIGINT or SIGTERM (a BaseException, as KeyboardInterrupt:
  no `except Exception` on the way may swallow it).

  Attributes:
    signum: the signal.
    message: what was kept and how to go on (set by the sweep).
  """

  def __init__(self, signum, message=''):
    super().__init__(signum, message)
    self.signum = signum
    self.message = message

  @property
  def exit_status(self):
    """The shell's status for a process ended by the signal: 130, 143."""
    return 128 + self.signum


@contextlib.contextmanager
def interrupts_raise():
  """Within: SIGINT and SIGTERM raise `Interrupted` in the main thread.

  Only the first signal raises; later ones are ignored while the sweep
  cleans up, so a second Ctrl-C cannot break the clean-up into tracebacks.
  Outside the main thread (where Python runs no signal handlers) it does
  nothing.
  """
  if threading.current_thread() is not threading.main_thread():
    yield
    return

  def handler(signum, frame):
    del frame
    for s in _SIGNALS:
      signal.signal(s, signal.SIG_IGN)
    raise Interrupted(signum)

  previous = {s: signal.signal(s, handler) for s in _SIGNALS}
  try:
    yield
  finally:
    for s, old in previous.items():
      signal.signal(s, old)


class JobFailed(RuntimeError):
  """A job raised while training: a bug to see with its traceback, not a
  bad input (those are refused before anything runs). The jobs that ended
  before it are recorded; rerunning resumes."""


def result(job, get):
  """`get()`, with a job's exception turned into `JobFailed`."""
  try:
    return get()
  except Exception as err:  # pylint: disable=broad-except
    raise JobFailed(f'job {job.key} failed: {type(err).__name__}: {err}; the '
                    'finished jobs are kept, rerun to resume') from err


def run_in_process(jobs, config, metrics_path, progress, finished,
                   store=None):
  """Runs the jobs one after another in this process (no start-up cost,
  easy to debug); `store`: where they write checkpoints
  (`launch.sweep.resume`)."""

  class _Direct:  # The progress queue of in-process jobs.

    def put(self, item):
      key, episodes, successes, steps = item
      progress.add(episodes, successes, key, steps)

  for job in jobs:
    record, checkpoint = result(job, lambda job=job: jobs_lib.run_job(
        job, config, metrics_path(job), _Direct(), store=store))
    finished(job, record, checkpoint)


_WORKER_QUEUE = None


def _watch_parent(parent_pid):
  """Ends this worker soon after the driver dies, whatever killed it.

  A SIGKILLed (or out-of-memory killed) driver runs no clean-up, and
  ProcessPoolExecutor's workers would train on, orphaned, for the rest of
  their job; when the driver dies, the worker's parent changes.
  """
  while True:
    if os.getppid() != parent_pid:
      os._exit(1)  # pylint: disable=protected-access
    time.sleep(0.5)


def _init_worker(queue, parent_pid):
  global _WORKER_QUEUE
  # Ignored first, then unblocked: a signal that came while the worker
  # started (blocked since the driver spawned it) is dropped, not raised.
  for s in _SIGNALS:
    signal.signal(s, signal.SIG_IGN)
  signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
  _WORKER_QUEUE = queue
  threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                   name='watch-parent').start()


def _worker_run_job(job, config, path, store):
  # One torch thread per worker: the workers share the cores.
  return jobs_lib.run_job(job, config, path, _WORKER_QUEUE, 1, store=store)


def run_local(jobs, config, metrics_path, progress, finished, num_workers,
              store=None):
  """Runs the jobs on `num_workers` local processes (one job in this one),
  writing checkpoints to `store`.

  On any exit but success (an interrupt, a failed job) the workers are
  killed before the pool is shut down: a worker blocked on writing its
  result or progress to the driver would otherwise hold the shutdown.
  """
  workers = min(num_workers, len(jobs))
  if workers == 1:
    run_in_process(jobs, config, metrics_path, progress, finished, store)
    return
  context = multiprocessing.get_context('spawn')
  # A plain queue handed to the workers when they start (no manager process,
  # which would outlive a killed driver).
  queue = context.Queue()
  before = set(multiprocessing.active_children())
  pool = concurrent.futures.ProcessPoolExecutor(
      workers, mp_context=context, initializer=_init_worker,
      initargs=(queue, os.getpid()))
  try:
    # The workers are spawned by `submit`, with the signals blocked: they
    # start with them blocked, and a signal meanwhile waits for the driver.
    signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)
    try:
      futures = {pool.submit(_worker_run_job, job, config,
                             metrics_path(job), store): job for job in jobs}
    finally:
      signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
    pending = set(futures)
    while pending:
      done, pending = concurrent.futures.wait(
          pending, timeout=0.25,
          return_when=concurrent.futures.FIRST_COMPLETED)
      while not queue.empty():
        key, episodes, successes, steps = queue.get()
        progress.add(episodes, successes, key, steps)
      progress.tick()
      for future in done:
        job = futures[future]
        record, checkpoint = result(job, future.result)
        finished(job, record, checkpoint)
  except BaseException:
    for process in set(multiprocessing.active_children()) - before:
      process.kill()
    pool.shutdown(wait=True, cancel_futures=True)
    raise
  pool.shutdown(wait=True)
