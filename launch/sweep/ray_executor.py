"""Running a sweep's jobs as Ray tasks: connecting to a cluster (or starting
a Ray of the run's own), checking that every node reaches the checkpoint
store, and running the jobs with retries.

A task whose worker or node is lost is retried by Ray (`max_retries`) and
resumes from its job's last checkpoint (`launch.sweep.resume`), which it
writes to a store every node reaches (`launch.sweep.storage`); a job that
raises is not retried. As `launch.sweep.executors`, the driver writes
each finished job through the `finished` callback.
"""

import os
import socket
import time

from launch.sweep import executors
from launch.sweep import jobs as jobs_lib


def _import_ray():
  try:
    import ray  # pylint: disable=import-outside-toplevel
  except ImportError:
    raise ValueError("--launcher=ray needs Ray: pip install -e '.[ray]'"
                     ) from None
  return ray


RAY_TOKEN_FILE = os.path.expanduser('~/.ray/auth_token')


def _probe(ray_address, timeout=5.0):
  """Fails fast where nothing listens at a `host:port` address.

  `ray.init` waits on an address where no cluster runs (a stopped one) for
  minutes; a TCP connect says so at once.

  Raises:
    ValueError: one line, naming the address and what to check.
  """
  host, sep, port = ray_address.rpartition(':')
  if not sep or '://' in ray_address or not port.isdigit():
    return  # 'auto', ray:// client addresses: left to Ray.
  try:
    socket.create_connection((host, int(port)), timeout=timeout).close()
  except OSError as err:
    raise ValueError(
        f'cannot connect to the Ray cluster at {ray_address} '
        f'({err.strerror or err}): is it running? Start one with `ray start '
        f'--head --port={port}`, or leave out --ray_address for a Ray of '
        'the run\'s own.') from None


def check_ray():
  """Raises ValueError (one line: how to install it) where Ray is missing."""
  _import_ray()


def connect_ray(num_workers, ray_address=None):
  """Starts a Ray of this run's own, or connects to a cluster.

  Returns:
    A function that undoes what this call did (shuts Ray down if it
    started or connected it), to call when the sweep ends.

  Raises:
    ValueError: Ray missing, or the cluster not reachable (one line: what
      to check).
  """
  ray = _import_ray()
  if ray.is_initialized():
    return lambda: None
  if not ray_address:
    # address='local' always starts a new local Ray: a bare ray.init() would
    # attach to whatever cluster `ray start` last recorded on this machine,
    # even one stopped since.
    ray.init(address='local', num_cpus=num_workers, include_dashboard=False,
             log_to_driver=False)
    return ray.shutdown
  _probe(ray_address)
  try:
    ray.init(address=ray_address, log_to_driver=False)
  except Exception as err:  # pylint: disable=broad-except
    # Ray raises ConnectionError, RuntimeError or its own errors here.
    first = next((line for line in str(err).splitlines() if line.strip()),
                 type(err).__name__)
    raise ValueError(
        f'cannot connect to the Ray cluster at {ray_address} ({first}). '
        f'Check that `ray status --address={ray_address}` works; a cluster '
        'with token authentication (Ray >= 2.59 enables it by default) '
        'needs RAY_AUTH_MODE=token in the launcher\'s environment and its '
        f'token in {RAY_TOKEN_FILE} or RAY_AUTH_TOKEN.') from None
  return ray.shutdown


def _sees(store, name):
  """On a Ray node: whether `name` is in `store` (Ray calls this)."""
  try:
    return store.exists(name)
  except Exception:  # pylint: disable=broad-except
    return False


def check_store_on_ray(store, timeout=60.0):
  """Refuses, before any job starts, a checkpoint store that some node of
  the Ray cluster cannot reach: a probe file written here must be seen by
  a task on every alive node.

  Raises:
    ValueError: one line, naming the store and the nodes that miss it.
  """
  ray = _import_ray()
  from ray.util import scheduling_strategies  # pylint: disable=import-outside-toplevel
  name = f'.probe-{os.getpid()}-{time.time_ns()}'
  store.write(name, b'probe')
  try:
    nodes = [n for n in ray.nodes() if n.get('Alive')]
    probe = ray.remote(num_cpus=0, max_retries=0)(_sees)
    refs = [probe.options(scheduling_strategy=(
        scheduling_strategies.NodeAffinitySchedulingStrategy(
            n['NodeID'], soft=False))).remote(store, name) for n in nodes]
    try:
      seen = ray.get(refs, timeout=timeout)
    except Exception:  # pylint: disable=broad-except
      seen = [False] * len(nodes)
  finally:
    store.remove(name)
  missing = [n.get('NodeManagerAddress', n['NodeID'])
             for n, ok in zip(nodes, seen, strict=True) if not ok]
  if missing:
    raise ValueError(
        f'checkpoint_dir {store.location} is not reachable from the Ray '
        f'node{"s" if len(missing) > 1 else ""} {", ".join(missing)}: give '
        '--config.checkpoint_dir a directory every node mounts or a URI '
        '(s3://, gs://), or --config.checkpoint_seconds=0 to write none.')


def run_ray(jobs, config, progress, finished, store=None, max_retries=3):
  """Runs the jobs as Ray tasks of one CPU each (no per-update metrics; the
  learning episodes reach the progress bar every few seconds).

  The tasks write checkpoints to `store` (one every node reaches:
  `check_store_on_ray`). A task whose worker or node is lost is retried
  up to `max_retries` times by Ray and resumes from its last checkpoint; a
  job that raises is not retried (a bug gives the same error again).
  """
  ray = _import_ray()
  from ray.util import queue as ray_queue  # pylint: disable=import-outside-toplevel
  # The tasks' episodes come through a queue actor that takes no CPU (the
  # tasks have them all).
  queue = ray_queue.Queue(actor_options={'num_cpus': 0})
  try:
    remote = ray.remote(num_cpus=1, max_retries=max_retries,
                        retry_exceptions=False)(jobs_lib.run_job)
    refs = {remote.remote(job, config, None, Batched(queue), 1,
                          store=store): job for job in jobs}
    pending = list(refs)
    while pending:
      done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
      waiting = queue.size()
      if waiting:
        for key, episodes, successes, steps in queue.get_nowait_batch(
            waiting):
          progress.add(episodes, successes, key, steps)
      progress.tick()
      for ref in done:
        job = refs[ref]
        record, checkpoint = executors.result(job, lambda ref=ref: ray.get(ref))
        finished(job, record, checkpoint)
  finally:
    try:
      queue.shutdown(force=True)
    except Exception:  # pylint: disable=broad-except
      pass  # Ray going down already takes the actor with it.


class Batched:
  """A progress queue for a job far from the driver (a Ray task): sums its
  events and puts them to `queue` (with `put_nowait_batch`, as Ray's queue
  actor has) at most every `interval` seconds, the first at once; one
  remote call per event would cost the job a round trip every few episodes.

  The last events may never be sent (nothing tells it its job ended):
  `Progress.job_done` counts them when the job's result comes.
  """

  def __init__(self, queue, interval=2.0, clock=time.monotonic):
    self._queue = queue
    self._interval = interval
    self._clock = clock
    self._key = None
    self._episodes = self._successes = self._steps = 0
    self._sent = None  # When the last batch was sent.

  def put(self, item):
    """Takes `(job key, episodes, successes, steps)`, as `run_job` puts
    them (steps None where unknown: the batch's are then unknown too)."""
    self._key, episodes, successes, steps = item
    self._episodes += episodes
    self._successes += successes
    self._steps = (None if steps is None or self._steps is None
                   else self._steps + steps)
    now = self._clock()
    if self._sent is not None and now - self._sent < self._interval:
      return
    self._sent = now
    try:
      self._queue.put_nowait_batch(
          [(self._key, self._episodes, self._successes, self._steps)])
    except Exception:  # pylint: disable=broad-except
      return  # The driver is gone or going: no reason to fail the job.
    self._episodes = self._successes = self._steps = 0
