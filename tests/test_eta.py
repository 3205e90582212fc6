"""The sweep's ETA (`launch.sweep.eta`) against hand-worked numbers: the
priors from the reference cells and the cost ratios, the schedule of the
jobs left over the workers, this machine's speed from the jobs measured;
then recorded timelines of the main job, replayed: within 20% of the truth
from the first minute on."""

import os

import pytest

from benchmarks import eta as eta_bench
from launch.sweep import costs
from launch.sweep import eta
from launch.sweep import experiment

DATA = os.path.join(os.path.dirname(__file__), 'data')


def test_a_prior_is_its_reference_cell_scaled_to_the_job():
  # baselines/scores/paper_protocol/insert4.json: PPO on insert4/g, 20 runs
  # x 1000 episodes in 66.3 s; 5 runs x 100 episodes are 1/40 of it.
  job = experiment.Job('insert4/g', 'ppo', (0, 1, 2, 3, 4))
  assert costs.prior_seconds(job, 100, 'paper') == pytest.approx(66.3 / 40)


def test_a_method_without_a_cell_costs_ppo_times_its_cost_ratio():
  # insert3/g under 'gae' has cells for PPO (61.0 s for 20 x 1000), APGT and
  # PTF only; shaping's cost ratio to PPO is 0.79 (paper tier) and 1.011
  # (ladder tier) in baselines/cost: their median, 0.9005.
  job = experiment.Job('insert3/g', 'shaping', (0, 1, 2, 3, 4))
  assert costs.prior_seconds(job, 200, 'gae') == pytest.approx(
      61.0 / 20000 * 0.9005 * 5 * 200)


def test_a_jobs_steps_come_only_from_a_cell_of_its_budget():
  # PPO on insert4/g: 1,724,816 steps for 20 runs x 1000 episodes of 2 s;
  # 5 runs of the same are a quarter. With another budget or time limit
  # the steps per episode differ (they shorten as a run learns): none.
  job = experiment.Job('insert4/g', 'ppo', (0, 1, 2, 3, 4))
  assert costs.prior_steps(job, 1000, 'paper', 2.0) == pytest.approx(
      1724816 / 4)
  assert costs.prior_steps(job, 100, 'paper', 2.0) is None
  assert costs.prior_steps(job, 1000, 'paper', 3.0) is None
  assert costs.steps([job], 1000, 'paper', 2.0) == {
      job.key: pytest.approx(1724816 / 4)}


def test_a_method_unknown_to_the_references_gets_the_rough_cost():
  # A plug-in: `Job.estimated_cost` at the references' seconds per unit of
  # it; a job twice as long costs twice as much.
  one = experiment.Job('reacher6/g', 'mine:Agent', (0,))
  two = experiment.Job('reacher6/g', 'mine:Agent', (0, 1))
  assert costs.prior_seconds(one, 100, 'paper') > 0
  assert costs.prior_seconds(two, 100, 'paper') == pytest.approx(
      2 * costs.prior_seconds(one, 100, 'paper'))
  assert costs.prior_seconds(object(), 100, 'paper') is None


def test_the_schedule_gives_each_pending_job_to_the_first_free_worker():
  # Workers free at 10 and 30: 20 goes to the first (ends at 30), the next
  # 20 to one free at 30 (ends at 50), 5 to the other (ends at 35).
  assert eta.schedule([10, 30], [20, 20, 5], 2) == 50
  # An idle worker takes the pending job at once.
  assert eta.schedule([10], [5], 2) == 10
  assert eta.schedule([], [100, 200, 100], 2) == 200
  assert eta.schedule([], [], 2) == 0.0
  assert eta.schedule([], [4, 4, 4], 1) == 12


def test_a_jobs_slowest_run_sets_its_end():
  # 100 s at its rate and a slowest run 10 s behind its mean: 110 s.
  assert eta.lag_left(100.0, 10.0) == 110.0
  # Once the first runs are done: 2 sqrt(10 x 2.5) = 10 s, not 12.5; the
  # two meet at naive = lag (20 s), and nothing left is nothing.
  assert eta.lag_left(2.5, 10.0) == pytest.approx(10.0)
  assert eta.lag_left(10.0, 10.0) == pytest.approx(20.0)
  assert eta.lag_left(0.0, 10.0) == 0.0


def test_a_running_jobs_seconds_left_hold_its_lag():
  estimator = eta.Estimator({'a': 1000}, {'a': None}, 1)
  estimator.start('a', 0.0)
  estimator.count('a', 10, 1.0)
  estimator.count('a', 110, 21.0)
  # 5 a second: 890 left in 178 s; its first 10 in 2 s at that rate (its
  # first count came 1 s in); 200 s in all, its lag 5% of it: 10 s.
  assert estimator.eta(21.0) == (pytest.approx(188.0), True)


@pytest.fixture
def no_lag(monkeypatch):
  """The hand-worked schedules below leave the lag out (tested above)."""
  monkeypatch.setattr(eta, 'LAG', 0.0)


def _estimator():
  totals = {'a': 1000, 'b': 1000, 'c': 1000}
  return eta.Estimator(totals, {'a': 100.0, 'b': 200.0, 'c': 100.0}, 2)


METHODS = {'a': 'ppo', 'b': 'ptf', 'c': 'ppo'}.get


def test_before_any_job_ran_the_eta_is_the_priors_schedule_not_grounded(no_lag):
  # a and b at once, c after a: 100 + 100, b's 200 ends with it.
  assert _estimator().eta(0.0, METHODS) == (200.0, False)


def test_a_running_jobs_rate_grounds_the_eta_and_this_machines_speed(no_lag):
  estimator = _estimator()
  estimator.start('a', 0.0)
  estimator.start('b', 0.0)
  estimator.count('a', 10, 1.0)
  estimator.count('b', 5, 1.0)
  # 14 s after a's first episodes: too soon for its rate; b's neither.
  estimator.count('a', 80, 15.0)
  seconds, grounded = estimator.eta(15.0, METHODS)
  assert not grounded
  # Both at their priors for what is left: a 100 x 920/1000, b 200 x
  # 995/1000; c (100) after a.
  assert seconds == pytest.approx(max(92.0 + 100.0, 199.0))
  estimator.count('a', 110, 21.0)
  seconds, grounded = estimator.eta(21.0, METHODS)
  assert grounded
  # a: 100 episodes in the 20 s since its first: 5 a second, 890 left in
  # 178 s; at that rate its 1000 take 200 s, twice its prior. b (ptf) has
  # no rate yet: its prior at the speed measured, 2 x 200 x 995/1000 =
  # 398 s. c (ppo, like a): 2 x 100 = 200 s, after a: 378 s.
  assert seconds == pytest.approx(398.0)


def test_a_finished_jobs_wall_time_sets_its_methods_speed(no_lag):
  estimator = _estimator()
  for key in 'ab':
    estimator.start(key, 0.0)
  estimator.count('a', 1000, 50.0)
  estimator.finish('a', 50.0)  # Half its prior: this machine is 2x faster.
  estimator.count('b', 10, 1.0)
  estimator.count('b', 110, 21.0)  # 5 a second: 890 left in 178 s.
  # b ran 1000 / 5 = 200 s against its 200 s prior: ptf at speed 1; c
  # (ppo) at a's speed, 0.5 x 100 = 50 s, on the worker a left.
  assert estimator.eta(21.0, METHODS) == (pytest.approx(178.0), True)


def test_early_in_a_job_its_prior_counts_for_what_is_not_done(no_lag):
  estimator = eta.Estimator({'a': 1000, 'c': 1000}, {'a': 100.0, 'c': 100.0},
                            2)
  estimator.start('a', 0.0)
  estimator.finish('a', 50.0)  # ppo at half its prior.
  estimator.start('c', 100.0)
  estimator.count('c', 10, 101.0)
  estimator.count('c', 110, 121.0)
  # c (ppo) at its rate: 890 left at 5 a second, 178 s; by its prior at
  # a's speed: 0.5 x 100 = 50 s, less the 22 s it has run (its first 10
  # episodes in 2 s at its rate, then 20 s), 28 s. 11% of its episodes
  # done: 0.11 x 178 + 0.89 x 28.
  assert estimator.eta(121.0, METHODS) == (
      pytest.approx(0.11 * 178 + 0.89 * 28), True)


def test_a_resumed_job_rates_from_its_first_count_not_from_zero(no_lag):
  estimator = eta.Estimator({'a': 1000}, {'a': None}, 1)
  estimator.start('a', 0.0)
  estimator.count('a', 600, 0.1)  # The episodes its checkpoint holds.
  estimator.count('a', 700, 20.1)  # 100 made in 20 s: 5 a second.
  assert estimator.eta(20.1) == (pytest.approx(60.0), True)


def test_without_a_worker_count_the_eta_waits_for_the_first_start():
  # A Ray cluster: how many jobs run at once is seen as they start.
  estimator = eta.Estimator({'a': 1000, 'b': 1000}, {'a': 10.0, 'b': 10.0})
  assert estimator.eta(0.0) == (None, False)
  estimator.start('a', 0.0)
  estimator.start('b', 0.0)
  assert estimator.eta(0.0) == (10.0, False)


def test_without_priors_the_eta_waits_for_a_measure(no_lag):
  estimator = eta.Estimator({'a': 1000, 'b': 1000}, {}, 1)
  assert estimator.eta(0.0) == (None, False)
  estimator.start('a', 0.0)
  estimator.count('a', 100, 1.0)
  assert estimator.eta(5.0) == (None, False)
  estimator.count('a', 200, 21.0)  # 5 a second: 800 left, 160 s; b alike.
  assert estimator.eta(21.0) == (pytest.approx(160.0 + 200.0), True)


def test_a_job_started_again_rates_afresh(no_lag):
  estimator = eta.Estimator({'a': 1000}, {'a': 100.0}, 1)
  estimator.start('a', 0.0)
  estimator.count('a', 10, 1.0)
  estimator.count('a', 510, 21.0)
  estimator.start('a', 30.0)  # Its worker was lost: from its checkpoint.
  estimator.count('a', 400, 30.5)
  seconds, grounded = estimator.eta(31.0)
  assert not grounded
  assert seconds == pytest.approx(100.0 * 600 / 1000)


# The main job (`configs/insert4.py`, 12 jobs on 2 workers) on this
# repository's 2-core machine, recorded by `python -m benchmarks.eta record`
# (docs/performance.md#the-eta): uninterrupted, then twice SIGKILLed at 4
# minutes and rerun (the reruns' timelines: 10 jobs, 2 resumed).
TIMELINES = ['insert4_uninterrupted.jsonl.gz', 'insert4_rerun_a.jsonl.gz',
             'insert4_rerun_b.jsonl.gz']


@pytest.mark.parametrize('name', TIMELINES)
def test_the_main_jobs_recorded_timelines_within_20_percent(name):
  # Replayed every 10 s: from the first minute until the last 10 s, the ETA
  # is within 20% of the seconds truly left until the last job ended.
  header, events = eta_bench.load(os.path.join(DATA, 'eta', name))
  readings = eta_bench.replay(header, events, every=10.0)
  worst, at = eta_bench.worst_error(readings, after=60.0, floor=10.0)
  assert worst is not None and worst <= 0.2, at
  # And one is shown from the start, on the priors alone until then.
  assert readings[0][1] is not None and not readings[0][2]
