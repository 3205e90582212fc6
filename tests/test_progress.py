"""The sweep's progress by hand, on a fake clock: an ETA from the priors and
the running jobs' own rates (known before any job finishes, resumed runs not
in the rate; tests/test_eta.py has its parts), each job counted once, a few plain lines where stderr is not a
terminal, and a Ray task's events sent in batches."""

import collections
import io

import pytest

from launch.sweep import eta
from launch.sweep import progress as progress_lib
from launch.sweep import ray_executor

Job = collections.namedtuple('Job', 'key seeds')


@pytest.fixture(autouse=True)
def no_lag(monkeypatch):
  """The hand-worked ETAs here leave out a job's lag behind its slowest run
  (tests/test_eta.py has it)."""
  monkeypatch.setattr(eta, 'LAG', 0.0)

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
  """Both jobs start training, as `run_job` says: `(key, 0, 0, 0)`."""
  progress.add(0, 0, 'a')
  progress.add(0, 0, 'b')


def test_eta_from_each_running_jobs_own_rate_before_any_job_finishes():
  clock = Clock()
  progress = _progress(clock)
  clock.now += 40  # The workers start up: not in any rate.
  _start(progress)
  assert progress.eta() is None  # No priors (these jobs have no cell).
  clock.now += 5
  progress.add(10, 2, 'a')
  progress.add(10, 3, 'b')
  clock.now += 10
  assert progress.eta() is None  # Too soon to tell.
  clock.now += 10
  progress.add(40, 0, 'a')
  progress.add(20, 0, 'b')
  # a: 40 episodes in the 20 s since its first: 2 a second, 150 left in
  # 75 s; b: 1 a second, 170 left in 170 s. Both running: 170 s.
  assert progress.eta() == pytest.approx(170.0)
  # Each running job's own success, in the order they started.
  assert progress.success() == pytest.approx([0.04, 0.1])
  assert progress.line() == (
      'episodes:  20% 80/400 ep [01:05, success 0.04 / 0.10, eta 02:50]')


def test_with_priors_the_eta_is_shown_at_once_and_marked_until_measured():
  clock = Clock()
  jobs = JOBS + (Job('c', (4, 5)),)
  progress = progress_lib.Progress(
      jobs, 100, file=io.StringIO(), plain=True, clock=clock,
      priors={'a': 100.0, 'b': 200.0, 'c': 100.0}, workers=2)
  # a and b at once, c after a: 200 s, on the priors alone.
  assert progress.eta_estimate() == (200.0, False)
  assert progress.line().endswith('eta ~03:20]')
  _start(progress)
  clock.now += 1
  progress.add(10, 0, 'a')
  clock.now += 20
  progress.add(50, 0, 'a')  # 2.5 a second: 140 left in 56 s; 80 s in all,
  # 0.8 of its prior: b at 0.8 x 200 = 160 s, c at 80 s after a.
  assert progress.eta_estimate() == (pytest.approx(160.0), True)
  assert progress.line().endswith('eta 02:40]')


def test_a_job_with_known_steps_is_timed_by_them():
  clock = Clock()
  progress = progress_lib.Progress(
      JOBS, 100, file=io.StringIO(), plain=True, clock=clock,
      steps={'a': 10000})
  progress.add(0, 0, 'b')
  progress.add(200, 0, 'b', None)  # b, timed by its episodes, is done.
  progress.job_done(JOBS[1], 'finished b in 50 s', 50.0)
  progress.add(0, 0, 'a')
  clock.now += 1
  progress.add(1, 0, 'a', 100)
  clock.now += 20
  progress.add(49, 0, 'a', 2000)
  # 2000 steps in the 20 s since its first count: 100 a second, 7900 left
  # in 79 s (by its episodes, 49 in 20 s, 150 left: 61 s; its first
  # episodes were the longest).
  assert progress.eta() == pytest.approx(79.0)
  # Steps not known (an old checkpoint's) count at its steps per episode.
  progress.add(10, 0, 'a', None)
  assert progress._work['a'] == pytest.approx(2100 + 10 * 10000 / 200)
  # More steps than its prior with episodes left: timed by its episodes
  # from then on (its rate afresh: the ETA waits for it, as a job without
  # a prior does).
  progress.add(10, 0, 'a', 10 ** 6)
  assert progress._work['a'] == 70
  clock.now += 20
  progress.add(20, 0, 'a', 1000)
  assert progress.eta() == pytest.approx((200 - 90) / 1.0)


def test_a_job_timed_by_steps_is_done_at_its_last_episode():
  clock = Clock()
  progress = progress_lib.Progress(
      JOBS, 100, file=io.StringIO(), plain=True, clock=clock,
      steps={'a': 10000, 'b': 10000})
  _start(progress)
  progress.add(200, 0, 'a', 9000)  # Fewer steps than its prior: done.
  assert progress._work['a'] == 10000


def test_resumed_runs_show_as_done_but_are_not_in_the_rate():
  clock = Clock()
  # Four runs of the workdir already done: 400 episodes of 800.
  progress = _progress(clock, done_runs=4)
  assert (progress.done, progress.total) == (400, 800)
  _start(progress)
  progress.add(60, 0, 'a')  # The episodes job a's checkpoint holds.
  assert progress.eta() is None  # Nothing done now yet.
  clock.now += 20
  progress.add(40, 0, 'a')
  # 40 episodes in 20 s (not 100): 100 left at 2 a second, 50 s; b, alike
  # (200 at 2 a second), 100 s.
  assert progress.eta() == pytest.approx(100.0)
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
  progress.job_done(JOBS[0], 'finished a in 23 s', 23.0)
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
  # The ETA as soon as it is measured (`eta.GROUND` s after job a's first
  # episodes), not a minute later: a at 4 every 3 s, 176 left in 132 s; b
  # alike, 150 s.
  assert ' ep [00:15, success 0.25, eta 02:30]' in lines[1], text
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
  clock.now += 1
  for _ in range(100):
    progress.add(1, 1, 'a')
  clock.now += 20
  for _ in range(100):
    progress.add(1, 1, 'a')
  # Per event the bar reuses the ETA of the last half second; a tick
  # brings it up to date: a has all its 200, in the 22 s since it started;
  # b, alike, 22 s.
  clock.now += 1
  progress.tick()
  assert 'eta 00:22' in progress.bar.postfix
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
  batched = ray_executor.Batched(queue, interval=2.0, clock=clock)
  batched.put(('a', 3, 1, 30))  # The first at once: the ETA comes early.
  for _ in range(10):
    clock.now += 0.5
    batched.put(('a', 2, 1, 20))
  assert queue.items == [('a', 3, 1, 30), ('a', 8, 4, 80), ('a', 8, 4, 80)]


def test_a_ray_task_goes_on_when_the_queue_is_gone():

  class Gone:

    def put_nowait_batch(self, items):
      raise RuntimeError('actor died')

  batched = ray_executor.Batched(Gone(), clock=Clock())
  batched.put(('a', 3, 1, None))  # Does not raise.


