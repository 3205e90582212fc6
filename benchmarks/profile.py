"""Where a job's time goes, each part against its limit measured in the run.

    python -m benchmarks.profile --config=configs/insert4.py \
        [--target=insert4/g] [--method=ppo] [--config.num_seeds=20] \
        [--config.episodes=1000]

Runs one job (one target, one method, all its runs batched in one process)
through the launcher's own path, `launch.sweep.driver.run` with one in-process
worker, into a temporary workdir, with timers around the parts of the loop:

- physics: `VectorEnv._step_physics` (the `mj_step` calls and the Python
  loop over sub-envs around them);
- simulation overhead: the rest of `VectorEnv.step` and `reset` (resets,
  observations, rewards, the info dict);
- act, observe and update: the agent's three calls;
- the loop: `agents.loop.train` outside those calls (episode bookkeeping);
- the launcher: `sweep.run` outside training (config and agent checks,
  building the env and agent, the record, the checkpoint, the report), and
  Python's start-up with the launcher's imports (a fresh interpreter).

Each part is set against a limit measured in the same run on the same data:

- physics: a bare loop of `mj_step` over the same `MjData`s (every sub-env,
  random controls) for as many control steps as the job took;
- the networks: the same batched forward passes of the actor and critic
  that `act` makes, and the same minibatch forward/backward passes and Adam
  steps that `update` makes (actor, critic, a summed loss), in a tight loop
  with no Python around them; and the share of that limit the matrix
  products alone take (`torch.baddbmm`, fp32), which no rewriting of the
  Python can lower on this CPU.

Also prints the peak memory (max RSS) of the process. A benchmark, never a
test: its figures depend on the machine and its load.
"""

import collections
import functools
import os
import resource
import subprocess
import sys
import tempfile
import time

from absl import app
from absl import flags
from ml_collections import config_flags

os.environ.setdefault('MUJOCO_GL', 'egl')

# pylint: disable=wrong-import-position
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

import hetero_suite  # noqa: E402
from agents import loop  # noqa: E402
from launch.sweep import jobs as jobs_lib  # noqa: E402
from launch.sweep import driver as sweep  # noqa: E402
# pylint: enable=wrong-import-position

_CONFIG = config_flags.DEFINE_config_file(
    'config', 'configs/insert4.py', 'Experiment config file.')
_TARGET = flags.DEFINE_string('target', None,
                              'Target task id; default: the first target.')
_METHOD = flags.DEFINE_string('method', 'ppo', 'Method name.')

_TIMES = collections.defaultdict(float)
_CALLS = collections.Counter()


def _timed(name, fn):
  @functools.wraps(fn)
  def wrapper(*args, **kwargs):
    start = time.perf_counter()
    try:
      return fn(*args, **kwargs)
    finally:
      _TIMES[name] += time.perf_counter() - start
      _CALLS[name] += 1
  return wrapper


class _Capture:
  """Instruments the job's VectorEnv and agent as the launcher builds them."""

  def __init__(self):
    self.venv = None
    self.agent = None

  def install(self):
    for_seeds = hetero_suite.VectorEnv.for_seeds
    make_agent = jobs_lib.make_agent

    def timed_for_seeds(*args, **kwargs):
      venv = for_seeds(*args, **kwargs)
      venv._step_physics = _timed('physics', venv._step_physics)  # pylint: disable=protected-access
      venv.step = _timed('env.step', venv.step)
      venv.reset = _timed('env.reset', venv.reset)
      self.venv = venv
      return venv

    def timed_make_agent(*args, **kwargs):
      agent = make_agent(*args, **kwargs)
      if self.venv is not None and self.agent is None:  # The job's agent.
        for name in ('act', 'observe', 'update'):
          setattr(agent, name, _timed(name, getattr(agent, name)))
        self.agent = agent
      return agent

    hetero_suite.VectorEnv.for_seeds = timed_for_seeds
    jobs_lib.make_agent = timed_make_agent
    jobs_lib.run_job = _timed('job', jobs_lib.run_job)
    loop.train = _timed('train', loop.train)
    # The launcher's own parts.
    sweep.experiment_lib.check_agents = _timed(
        'launcher: agent checks', sweep.experiment_lib.check_agents)
    sweep.workdir_lib.write_result = _timed('launcher: record + checkpoint',
                                            sweep.workdir_lib.write_result)
    sweep.report_lib.write_report = _timed('launcher: report',
                                           sweep.report_lib.write_report)


def bare_physics(venv, steps, seed=0):
  """Seconds of `steps` control steps of every sub-env: `mj_step` alone."""
  rng = np.random.default_rng(seed)
  views = [(e.physics.model.ptr, e.physics.data.ptr, e.physics.data.ctrl)
           for e in (venv.sub_env(i) for i in range(venv.num_envs))]
  n_sub = venv._n_sub_steps  # pylint: disable=protected-access
  controls = rng.uniform(-1, 1, (64, venv.num_envs, venv.act_dim))
  start = time.perf_counter()
  for t in range(steps):
    for (m, d, ctrl), a in zip(views, controls[t % 64], strict=True):
      ctrl[:] = a
      mujoco.mj_step(m, d, n_sub)
  return time.perf_counter() - start


def bare_networks(agent, act_calls, minibatch_steps):
  """Seconds of the job's network work with no Python around it.

  Returns (act seconds, update seconds, matmul-only update seconds).
  """
  cfg = agent.config
  r, obs_dim = agent.num_seeds, agent.task.obs_dim
  m = cfg.num_envs * cfg.rollout_length // cfg.num_minibatches
  x_act = torch.randn(r, cfg.num_envs, obs_dim)
  x = torch.randn(r, m, obs_dim)
  start = time.perf_counter()
  with torch.no_grad():
    for _ in range(act_calls):
      agent.actor(x_act)
      agent.critic(x_act)
  act = time.perf_counter() - start
  params = [p.detach().clone().requires_grad_() for p in agent.parameters()]
  opt = torch.optim.Adam(params, lr=cfg.learning_rate, eps=cfg.adam_eps)
  actor_params = params[:len(agent.actor.layers) * 2]
  critic_params = params[len(agent.actor.layers) * 2 + 1:]

  def mlp(p, h):
    for i in range(0, len(p), 2):
      h = torch.baddbmm(p[i + 1], h, p[i])
      if i + 2 < len(p):
        h = torch.relu(h)
    return h

  start = time.perf_counter()
  for _ in range(minibatch_steps):
    loss = mlp(actor_params, x).sum() + mlp(critic_params, x).sum()
    opt.zero_grad()
    loss.backward()
    opt.step()
  update = time.perf_counter() - start
  # The matrix products alone: forward, and the two products of each
  # layer's backward (input gradient, except the first layer, and weight).
  shapes = [tuple(p.shape) for p in actor_params[::2] + critic_params[::2]]
  weights = [torch.randn(s) for s in shapes]
  inputs = [torch.randn(r, m, s[1]) for s in shapes]
  outs = [torch.randn(r, m, s[2]) for s in shapes]
  first = {0, len(actor_params) // 2}
  start = time.perf_counter()
  for _ in range(minibatch_steps):
    for k, (w, h, g) in enumerate(zip(weights, inputs, outs, strict=True)):
      torch.bmm(h, w)
      torch.bmm(h.transpose(1, 2), g)
      if k not in first:
        torch.bmm(g, w.transpose(1, 2))
  matmul = time.perf_counter() - start
  return act, update, matmul


def startup_seconds():
  """Python's start-up with the launcher's imports, in a fresh process."""
  start = time.perf_counter()
  subprocess.run([sys.executable, '-c', 'import launch.run'], check=True,
                 env=dict(os.environ, MUJOCO_GL='egl'))
  return time.perf_counter() - start


def _row(name, seconds, total, limit=None, note=''):
  ratio = f'{seconds / limit:.1f}x' if limit else ''
  return (f'| {name} | {seconds:.2f} | {100 * seconds / total:.0f}% | '
          f'{ratio} | {note} |')


def main(argv):
  del argv
  config = _CONFIG.value
  target = _TARGET.value or config.targets.split(',')[0].strip()
  config.targets = target
  config.methods = _METHOD.value
  config.num_workers = 1
  config.export_sources = False
  capture = _Capture()
  capture.install()
  run_seconds = _timed('run', sweep.run)
  with tempfile.TemporaryDirectory() as workdir:
    run_seconds(config, os.path.join(workdir, 'profile'),
                command='benchmarks.profile')
  venv, agent = capture.venv, capture.agent
  steps = _CALLS['env.step']
  env_steps = steps * venv.num_envs
  cfg = agent.config
  updates = steps // cfg.rollout_length
  minibatch_steps = updates * cfg.update_epochs * cfg.num_minibatches
  physics_limit = bare_physics(venv, steps)
  act_limit, update_limit, matmul = bare_networks(agent, _CALLS['act'],
                                                  minibatch_steps)
  startup = startup_seconds()
  peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

  t = _TIMES
  physics = t['physics']
  sim = t['env.step'] + t['env.reset'] - physics
  learning = t['act'] + t['observe'] + t['update']
  loop_own = t['train'] - t['env.step'] - t['env.reset'] - learning
  launcher = t['run'] - t['train']
  total = t['run'] + startup
  print(f'{target} {_METHOD.value}: {agent.num_seeds} runs x {cfg.num_envs} '
        f'envs, {config.episodes} episodes, {env_steps:,} env steps, '
        f'{updates} updates; {env_steps / t["train"]:,.0f} env steps/s in '
        f'training, {env_steps / total:,.0f} end to end')
  print('| part | seconds | share | ratio to limit | limit |')
  print('|---|---:|---:|---:|---|')
  print(_row('physics (`_step_physics`)', physics, total, physics_limit,
             f'bare `mj_step` loop: {physics_limit:.2f} s'))
  print(_row('simulation overhead (rest of `VectorEnv`)', sim, total))
  print(_row('act', t['act'], total, act_limit,
             f'bare actor + critic forward: {act_limit:.2f} s'))
  print(_row('observe', t['observe'], total))
  print(_row('update', t['update'], total, update_limit,
             f'bare forward/backward + Adam: {update_limit:.2f} s, of which '
             f'matmuls {matmul:.2f} s'))
  print(_row('training loop bookkeeping', loop_own, total))
  print(_row('launcher (checks, env/agent build, record, report)', launcher,
             total))
  for name in sorted(k for k in t if k.startswith('launcher: ')):
    print(_row(f'- {name[len("launcher: "):]}', t[name], total))
  print(_row('- env and agent build, checkpoint bytes',
             t['job'] - t['train'], total))
  print(_row('Python start-up and imports', startup, total))
  print(f'| total | {total:.2f} | 100% | | |')
  print(f'peak memory (max RSS of this process): {peak_mb:,.0f} MB')


if __name__ == '__main__':
  app.run(main)
