"""The sweep's progress by hand, on a fake clock: an ETA from the episodes of
the running jobs (known before any job finishes, resumed runs not in the
rate), each job counted once, a few plain lines where stderr is not a
terminal, and a Ray task's events sent in batches."""

import collections
import io

import pytest

from launch.sweep import progress as progress_lib

Job = collections.namedtuple('Job', 'key seeds')

# Two jobs of two runs each, 100 episodes a run: 400 episodes.
JOBS = (Job('a', (0, 1)), Job('b', (2, 3)))


class Clock:
  """A fake clock: seconds that move only when a test says so."""

  def __init__(self):
    self.now = 1000.0

  def __call__(self):
    return self.now


class Tty(io.StringIO):
  """A stream that says it is a terminal."""

  def isatty(self):
    return True


def _progress(clock, done_runs=0, file=None, plain=True):
  return progress_lib.Progress(JOBS, 100, done_runs=done_runs,
                               file=io.StringIO() if file is None else file,
                               plain=plain, clock=clock)


def _start(progress):
  """Both jobs start training, as `run_job` says: `(key, 0, 0)`."""
  progress.add(0, 0, 'a')
  progress.add(0, 0, 'b')


def test_eta_from_the_first_episodes_before_any_job_finishes():
  clock = Clock()
  progress = _progress(clock)
  clock.now += 40  # The workers start up: not in the rate.
  _start(progress)
  assert progress.eta() is None
  clock.now += 5
  progress.add(10, 2, 'a')
  assert progress.eta() is None  # Too soon to tell.
  clock.now += 5
  progress.add(10, 3, 'b')
  # 20 episodes in the 10 s since the jobs started: 2 a second, 380 left,
  # 190 s.
  assert progress.eta() == pytest.approx(190.0)
  # Each running job's own success, in the order they started.
  assert progress.success() == pytest.approx([0.2, 0.3])
  assert progress.line() == (
      'episodes:   5% 20/400 ep [00:50, success 0.20 / 0.30, eta 03:10]')


def test_eta_from_the_rate_across_running_jobs():
  clock = Clock()
  progress = _progress(clock)
  _start(progress)
  for _ in range(3):  # Two workers, 20 episodes each every 10 s.
    clock.now += 10
    progress.add(20, 10, 'a')
    progress.add(20, 10, 'b')
  # 120 episodes in 30 s: 4 a second, 280 left, 70 s.
  assert progress.done == 120
  assert progress.eta() == pytest.approx(70.0)
  assert 'eta 01:10' in progress.line()
  assert progress.line().startswith('episodes:  30% 120/400 ep [00:30, ')


def test_resumed_runs_show_as_done_but_are_not_in_the_rate():
  clock = Clock()
  # Four runs of the workdir already done: 400 episodes of 800.
  progress = _progress(clock, done_runs=4)
  assert (progress.done, progress.total) == (400, 800)
  _start(progress)
  assert progress.eta() is None  # Nothing done now yet.
  clock.now += 50
  progress.add(100, 0, 'a')
  # 100 episodes in 50 s (not 500): 300 left at 2 a second, 150 s.
  assert progress.eta() == pytest.approx(150.0)
  assert progress.line().startswith('episodes:  62% 500/800 ep')


def test_a_job_is_counted_once_whichever_comes_first():
  clock = Clock()
  progress = _progress(clock)
  clock.now += 10
  progress.add(150, 0, 'a')  # More than job a has: counted up to its 200.
  progress.add(100, 0, 'a')
  assert progress.done == 200
  progress.add(30, 0, 'b')
  # Job b ends before its last events came through: they count now ...
  progress.job_done(JOBS[1], 'finished b in 10 s')
  assert progress.done == 400
  # ... and not again when they come late.
  progress.add(170, 0, 'b')
  assert progress.done == 400
  assert progress.eta() == 0.0


def test_a_job_that_starts_again_counts_afresh_from_its_checkpoint():
  # A Ray task retried after its worker died sends its start again, then
  # the episodes its checkpoint holds: those after it are no longer done.
  for plain in (True, False):
    clock = Clock()
    progress = _progress(clock, plain=plain,
                         file=io.StringIO() if plain else Tty())
    _start(progress)
    progress.add(80, 0, 'a')
    progress.add(50, 0, 'b')
    assert progress.done == 130
    progress.add(0, 0, 'a')  # Restarted ...
    assert progress.done == 50
    progress.add(60, 0, 'a')  # ... from a checkpoint of 60 episodes.
    assert progress.done == 110
    if not plain:
      assert progress.bar.n == 110
    progress.job_done(JOBS[0], 'finished a in 10 s')
    assert progress.done == 250


def test_the_heartbeat_comes_every_few_seconds_and_the_running_jobs_are_known():
  clock = Clock()
  beats = []
  progress = progress_lib.Progress(
      JOBS, 100, file=io.StringIO(), plain=True, clock=clock,
      heartbeat=lambda: beats.append(clock.now), heartbeat_seconds=10.0)
  _start(progress)
  for _ in range(30):
    clock.now += 1
    progress.add(1, 0, 'a')
    progress.tick()
  assert beats == [1000.0, 1010.0, 1020.0, 1030.0]
  assert progress.in_progress() == {'a': 30, 'b': 0}
  progress.job_done(JOBS[0], 'finished a in 30 s')
  assert progress.in_progress() == {'b': 0}


def test_finished_lines_go_to_stdout_and_the_plain_lines_to_the_file(capsys):
  clock = Clock()
  out = io.StringIO()
  progress = _progress(clock, file=out)
  clock.now += 23
  progress.job_done(JOBS[0], 'finished a in 23 s')
  progress.close()
  assert capsys.readouterr().out == 'finished a in 23 s\n'
  assert out.getvalue().splitlines() == [
      'episodes:   0% 0/400 ep [00:00, eta ?]',
      'episodes:  50% 200/400 ep [00:23, eta 00:23]']


def test_a_file_gets_a_few_lines_not_a_redraw_per_event(capsys):
  clock = Clock()
  out = io.StringIO()
  progress = _progress(clock, file=out)
  _start(progress)
  # Five fake minutes: an event every 0.1 s, a tick every 0.25 s, job a
  # finishing half-way.
  for step in range(3000):
    clock.now += 0.1
    if step % 30 == 0 and progress.done < 400:
      progress.add(4, 1, 'a' if progress.done < 200 else 'b')
    if step % 3 == 0:
      progress.tick()
    if step == 1500:
      progress.job_done(JOBS[0], 'finished a in 150 s')
  progress.close()
  capsys.readouterr()
  text = out.getvalue()
  lines = text.splitlines()
  # The start, the first ETA, one a minute (5), the finished job, the end.
  assert len(lines) <= 9, text
  assert len(text) < 1000
  assert '\r' not in text
  assert lines[0] == 'episodes:   0% 0/400 ep [00:00, eta ?]'
  # The ETA as soon as it is known (SETTLE s in), not a minute later.
  assert ' ep [00:10, success 0.25, eta 0' in lines[1], text
  assert lines[-1].startswith('episodes: ')


def test_the_live_success_is_each_running_jobs_own_and_does_not_jump():
  clock = Clock()
  progress = _progress(clock)
  progress.add(0, 0, 'a')
  for _ in range(10):
    progress.add(10, 8, 'a')  # Job a learnt: 0.8.
  assert progress.success() == pytest.approx([0.8])
  progress.add(0, 0, 'b')
  progress.add(10, 0, 'b')  # A fresh job at 0 leaves a's figure as it is.
  assert progress.success() == pytest.approx([0.8, 0.0])
  assert 'success 0.80 / 0.00' in progress.line()
  progress.job_done(JOBS[0], 'finished a in 10 s')
  progress.job_done(JOBS[1], 'finished b in 10 s')
  # None running: the last finished job's.
  assert progress.success() == pytest.approx([0.0])


def test_a_terminal_gets_the_bar_and_a_file_plain_lines():
  clock = Clock()
  terminal = progress_lib.Progress(JOBS, 100, file=Tty(), clock=clock)
  assert terminal.bar is not None
  terminal.close()
  plain = progress_lib.Progress(JOBS, 100, file=io.StringIO(), clock=clock)
  assert plain.bar is None


def test_the_bar_shows_the_eta_and_is_not_redrawn_per_event():
  clock = Clock()
  screen = Tty()
  progress = progress_lib.Progress(JOBS, 100, file=screen, clock=clock)
  _start(progress)
  clock.now += 10
  for _ in range(200):
    progress.add(1, 1, 'a')
  # 200 in 10 s: 20 a second, 200 left, 10 s.
  assert 'eta 00:10' in progress.bar.postfix
  progress.close()
  # Redrawn at most every half second, whatever the events: far fewer
  # redraws than the 200 events (however slowly this machine runs them,
  # the bound is loose).
  assert screen.getvalue().count('\r') < 50
  assert '200/400 ep' in screen.getvalue()


class FakeQueue:
  """Ray's queue as `Batched` uses it."""

  def __init__(self):
    self.items = []

  def put_nowait_batch(self, items):
    self.items.extend(items)


def test_a_ray_task_sends_its_events_summed_every_few_seconds():
  clock = Clock()
  queue = FakeQueue()
  batched = progress_lib.Batched(queue, interval=2.0, clock=clock)
  batched.put(('a', 3, 1))  # The first at once: the ETA comes early.
  for _ in range(10):
    clock.now += 0.5
    batched.put(('a', 2, 1))
  assert queue.items == [('a', 3, 1), ('a', 8, 4), ('a', 8, 4)]


def test_a_ray_task_goes_on_when_the_queue_is_gone():

  class Gone:

    def put_nowait_batch(self, items):
      raise RuntimeError('actor died')

  batched = progress_lib.Batched(Gone(), clock=Clock())
  batched.put(('a', 3, 1))  # Does not raise.


def test_eta_seconds():
  assert progress_lib.eta_seconds(30.0, 0, 400) is None
  assert progress_lib.eta_seconds(30.0, 100, 400) == pytest.approx(90.0)
  assert progress_lib.eta_seconds(30.0, 400, 400) == 0.0
