"""One sweep of seeds and methods, from a config to its report.

`run` checks everything before anything is written (the config, every
agent built once, the export target, Ray, the workdir's lock and config),
then trains the runs the workdir does not hold yet on an executor
(`launch.sweep.executors`), writes each finished job atomically
(`launch.sweep.workdir`), exports source models if asked (`launch.sweep.export`) and
writes the report (`launch.report`). Ctrl-C or SIGTERM stops it within
seconds, keeping every finished job; rerunning the same command resumes
with the same numbers. The workdir's layout is in `launch/sweep/workdir.py`.
"""

import os
import shlex
import sys
import time

from launch.sweep import costs
from launch.sweep import evaluation
from launch.sweep import executors
from launch.sweep import experiment as experiment_lib
from launch.sweep import export
from launch.sweep import jobs as jobs_lib
from launch.sweep import progress as progress_lib
from launch.sweep import ray_executor
from launch.sweep import resume
from launch.scoring import report as report_lib
from launch.sweep import tensorboard_log
from launch.sweep import workdir as workdir_lib

Interrupted = executors.Interrupted

# Environment variables that change what a command does, recorded with it.
RECORDED_ENV = ('PYTHONPATH', 'MUJOCO_GL')
RECORDED_ENV_PREFIX = 'HETERO_SUITE_'


def recorded_env(environ=None):
  """{name: value} of the variables of `environ` (default: this process's)
  that a rerun of the command needs: PYTHONPATH (where a plug-in lives),
  MUJOCO_GL and HETERO_SUITE_*."""
  environ = os.environ if environ is None else environ
  return {k: v for k, v in sorted(environ.items())
          if k in RECORDED_ENV or k.startswith(RECORDED_ENV_PREFIX)}


def default_command(args=None, env=None):
  """The launcher's command line with `args` (default: this process's),
  prefixed with the variables `env` sets (default: `recorded_env()`)."""
  args = sys.argv[1:] if args is None else args
  env = recorded_env() if env is None else env
  return ' '.join([f'{k}={shlex.quote(v)}' for k, v in env.items()]
                  + [shlex.join(['python', '-m', 'launch.run'] + list(args))])


def run(config, workdir=None, launcher='local', ray_address=None,
        overwrite=False, command=None):
  """Runs (or resumes) the sweep of `config` and writes the report.

  Args:
    config: the experiment's ConfigDict.
    workdir: default `workdir/<config.name>`.
    launcher: 'local' or 'ray'.
    ray_address: a Ray cluster's address; default: a Ray of the run's own.
    overwrite: allow exporting source models over existing ones outside
      the workdir.
    command: the command line recorded with the runs and exported sources.

  Returns:
    The path of `report.md`.

  Raises:
    ValueError: for a bad config, workdir or launcher, a workdir in use,
      or one that holds runs of another config or other source models.
    Interrupted: on SIGINT or SIGTERM, once the workers are stopped; its
      message says how many runs the workdir keeps.
    executors.JobFailed: a job raised (the finished ones are kept).
  """
  experiment = experiment_lib.build(config)
  if launcher not in ('local', 'ray'):
    raise ValueError(f"Unknown launcher {launcher!r}; valid: local, ray.")
  if config.get('tensorboard'):
    # Before the agents are built: the extra missing costs one line at once.
    tensorboard_log.check(launcher)
  workdir = workdir or workdir_lib.default_workdir(config)
  plain = workdir_lib.plain(config)
  restarting = experiment_lib.check_agents(experiment, plain)
  export.check_export(experiment, workdir, overwrite)
  if launcher == 'ray':
    ray_executor.check_ray()
  # Where the jobs write checkpoints (`launch.sweep.resume`): a bad URI is
  # refused here, before anything is written.
  store = resume.store_of(workdir, plain)
  plain['source_sha256'] = experiment.source_sha256()
  plain['command'] = command or default_command()
  # The sweep's progress, once its jobs start: what a stop loses.
  running = {}
  with executors.interrupts_raise():
    try:
      return _run(experiment, workdir, plain, launcher, ray_address, store,
                  running)
    except Interrupted as err:
      err.message = _stop_message(experiment, workdir, restarting, store,
                                  running.get('progress'))
      raise


def _lost(store, progress):
  """The learning episodes the running jobs did since their checkpoints
  (all of them for a job without one): those a stop loses."""
  lost = 0
  for key, episodes in (progress.in_progress() if progress else {}).items():
    found = resume.summary(store, key)
    lost += max(episodes - (found['episodes_done'] if found else 0), 0)
  return lost


def _stop_message(experiment, workdir, restarting, store, progress=None):
  """What a stop kept: the finished runs, the unfinished jobs' episodes
  up to their checkpoints, which methods' jobs restart whole, and the
  episodes done since the checkpoints, which are lost."""
  kept = sum(1 for run in workdir_lib.completed_runs(workdir)
             if run[0] in experiment.targets)
  out = f'{kept} run{"" if kept == 1 else "s"} kept in {workdir}'
  jobs, episodes, budget = resume.kept(store)
  if jobs:
    out += (f', and {episodes:,} of {budget:,} episodes of {jobs} unfinished '
            f'job{"" if jobs == 1 else "s"} in their checkpoints')
  if restarting:
    out += (f' ({", ".join(restarting)}: no train_state, so '
            f'{"its" if len(restarting) == 1 else "their"} unfinished jobs '
            'restart)')
  lost = _lost(store, progress)
  if lost:
    out += f'; lost: {_plural(lost, "episode")} since the last checkpoint'
  return out + '; rerun the same command to resume'


def _run(experiment, workdir, plain, launcher, ray_address, store, running):
  config = experiment.config
  # Ray is connected to before the workdir is touched: a cluster that
  # cannot be reached leaves nothing behind.
  disconnect = (ray_executor.connect_ray(config.num_workers, ray_address)
                if launcher == 'ray' else (lambda: None))
  try:
    workdir_lib.create(workdir)
    with workdir_lib.Lock(workdir):
      workdir_lib.prepare(workdir, plain)
      _train(experiment, workdir, plain, launcher, store, running)
      out = export.export_dir(config, workdir)
      if out is not None:
        export.export_sources(workdir, experiment, out, plain['command'])
      if config.get('evaluation_episodes'):
        # Each run's mean action on fresh episodes, for the report.
        evaluation.write(workdir, evaluation.evaluate_workdir(
            workdir, config.evaluation_episodes), config.evaluation_episodes,
                         plain['command'])
      if config.get('watch'):
        _watch(experiment, workdir)
      return report_lib.write_report([workdir], workdir)
  finally:
    disconnect()


def _plural(n, word):
  return f'{n:,} {word}{"" if n == 1 else "s"}'


def _first_line(store, jobs, done, config):
  """`12 jobs to run: 2 resumed (12,923 episodes kept), 0 runs already
  done`: the jobs whose checkpoint (of this code) the rerun continues,
  and the learning episodes those hold."""
  resumed = episodes = 0
  for job in jobs:
    found = resume.summary(store, job.key)
    if found and found.get('code_version') in (
        None, jobs_lib.code_version(job, config)):
      resumed += 1
      episodes += found['episodes_done']
  out = f'{_plural(len(jobs), "job")} to run'
  if resumed:
    out += f': {resumed} resumed ({_plural(episodes, "episode")} kept)'
  return out + f', {_plural(done, "run")} already done'


def _watch(experiment, workdir):
  """A GIF of each method's median run on each target, beside PPO's
  (`launch.watch`; PPO's own where it is the sweep's only method)."""
  from launch.sweep import watching as watch  # pylint: disable=import-outside-toplevel
  names = [m.name for m in experiment.methods]
  shown = [m for m in names if m not in watch.ppo_names(names)] or names
  for target in experiment.targets:
    for method in shown:
      try:
        print(f'watch: {watch.watch(workdir, target, method)}', flush=True)
      except ValueError as err:  # The runs and the report stand without.
        print(f'watch: none for {method} on {target} ({err})', flush=True)


def _partial_report(workdir, partial):
  """Rewrites the report of the jobs done so far; a report that cannot be
  written yet (a line says why) never stops the sweep."""
  try:
    report_lib.write_report([workdir], workdir, partial=partial)
  except Exception as err:  # pylint: disable=broad-except
    first = (str(err).strip().splitlines() or [type(err).__name__])[0]
    print(f'partial report not written ({first}); the sweep goes on',
          flush=True)


def _train(experiment, workdir, plain, launcher, store, running):
  """Trains every run the workdir does not hold yet, the jobs writing
  their checkpoints to `store`; `running['progress']` is the sweep's
  progress once they start.

  As each job but the last ends, `report.md` is rewritten with every
  verdict the finished jobs give (marked partial: PPO runs first, so
  its verdicts come early); the sweep's end writes the whole report.
  The launch is recorded in `sweeps.jsonl` however it ends.
  """
  config = experiment.config
  jobs = experiment.pending_jobs(workdir_lib.completed_runs(workdir))
  done = len(experiment.seeds) * len(experiment.targets) * len(
      experiment.methods) - sum(len(j.seeds) for j in jobs)
  checkpointing = jobs and plain.get('checkpoint_seconds', 60)
  if checkpointing and launcher == 'ray':
    ray_executor.check_store_on_ray(store)
  if jobs:
    resume.claim(store, workdir, plain)
    resume.remove_finished(store, workdir)
    resume.check(store, jobs, plain)
  print(f'{config.name}: {_first_line(store, jobs, done, plain)}, '
        f'workdir {workdir}', flush=True)
  workdir_lib.log_killed(workdir)  # A launch a SIGKILL ended, if any.
  if not jobs:
    return
  workdir_lib.begin_launch(workdir, jobs, launcher, plain.get('command'),
                           jobs_lib.code_version())
  start = time.time()
  progress = progress_lib.Progress(
      jobs, config.episodes, done_runs=done,
      heartbeat=lambda: workdir_lib.heartbeat(workdir),
      heartbeat_seconds=workdir_lib.HEARTBEAT_SECONDS,
      priors=costs.priors(jobs, config.episodes, config.protocol),
      workers=config.num_workers if launcher == 'local' else None,
      steps=costs.steps(jobs, config.episodes, config.protocol,
                        config.time_limit))
  running['progress'] = progress
  ended = []

  def finished(job, record, checkpoint):
    workdir_lib.write_result(workdir, job, record, checkpoint)
    resume.remove(store, job)  # The result holds it all now.
    ended.append(job)
    progress.job_done(job, f'finished {job.key} in '
                      f'{record["wall_seconds"]:.0f} s',
                      record['wall_seconds'])
    if len(ended) < len(jobs):
      _partial_report(workdir, f'{len(ended)} of {len(jobs)} jobs of the '
                      'running sweep done')

  end = 'failed'
  try:
    if launcher == 'local':
      executors.run_local(
          jobs, plain, lambda job: workdir_lib.metrics_path(workdir, job),
          progress, finished, config.num_workers, store)
    else:
      ray_executor.run_ray(jobs, plain, progress, finished, store,
                           config.get('ray_max_retries', 3))
    end = 'done'
  except Interrupted:
    end = 'interrupted'
    raise
  finally:
    progress.close()
    workdir_lib.end_launch(workdir, end)
  print(f'sweep done in {time.time() - start:.0f} s', flush=True)
