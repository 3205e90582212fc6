"""Watching a trained policy (`python -m launch.watch`): one run of a
sweep on its target, beside PPO's run of the same seed, rendered to a GIF
or MP4.

A shipped method is PPO underneath and restores into one
(`agents.evaluate.load_policy`); a plug-in, which may act its own way, is
built again from the job's record, with its sources (`load_agent`). The
episode is the run's deterministic policy on a fresh episode seeded apart
from training, as `agents.evaluate`'s; each frame is rendered after its
step, so the episode's last frame is its own (the next step would reset
it).
"""

import glob
import json
import os

import numpy as np

import hetero_suite
from agents import core as agents_core
from agents.evaluate import load_policy
from hetero_suite import rendering
from launch.sweep import methods as methods_lib

# Evaluation episodes are seeded from this offset plus the run's seed, as
# `agents.evaluate.evaluate`'s: apart from every training episode.
EVAL_SEED = 10_000
_TITLE_HEIGHT = 34


def _records(workdir):
  out = []
  for path in sorted(glob.glob(os.path.join(workdir, 'runs', '*.json'))):
    with open(path) as f:
      out.append((os.path.basename(path)[:-5], json.load(f)))
  if not out:
    raise ValueError(f'{workdir} holds no finished runs (runs/*.json); give '
                     'a workdir that python -m launch.run trained.')
  return out


def _is_ppo(method):
  try:
    return methods_lib.parse(method).agent == 'ppo'
  except ValueError:
    return False  # A plug-in that cannot be imported here is not PPO.


def ppo_names(methods):
  """The PPO methods among `methods` (on any network)."""
  return [m for m in methods if _is_ppo(m)]


def _network(method):
  try:
    return methods_lib.parse(method).network
  except ValueError:
    return None


def final_success(record):
  """Each run's learning success over the last fifth of its episodes."""
  out = []
  for success in record['success']:
    success = np.asarray(success, dtype=float)
    out.append(float(success[-max(len(success) // 5, 1):].mean()))
  return out


def choose(records, target=None, method=None, run='median'):
  """(job key, record, seed) of the run to watch.

  Raises:
    ValueError: one line, for a target, method or run the workdir lacks,
      naming the valid ones.
  """
  targets = sorted({r['target'] for _, r in records})
  target = target or targets[0]
  if target not in targets:
    raise ValueError(f'--target={target} is not in the workdir; valid: '
                     f'{", ".join(targets)}.')
  on_target = [(k, r) for k, r in records if r['target'] == target]
  methods = list(dict.fromkeys(r['method'] for _, r in on_target))
  if method is None:
    method = next((m for m in methods if not _is_ppo(m)), methods[0])
  if method not in methods:
    raise ValueError(f'--method={method} has no runs on {target}; valid: '
                     f'{", ".join(methods)}.')
  jobs = [(k, r) for k, r in on_target if r['method'] == method]
  runs = [(k, r, seed, score) for k, r in jobs
          for seed, score in zip(r['seeds'], final_success(r), strict=True)]
  if run in ('median', 'best'):
    ordered = sorted(runs, key=lambda x: (x[3], x[2]))
    pick = ordered[-1] if run == 'best' else ordered[(len(ordered) - 1) // 2]
  else:
    seeds = [x[2] for x in runs]
    pick = next((x for x in runs if str(x[2]) == str(run)), None)
    if pick is None:
      raise ValueError(f"--run={run} is not 'median', 'best' or a seed of "
                       f'{method} on {target}; its seeds: '
                       f'{", ".join(map(str, seeds))}.')
  return pick[:3]


def ppo_beside(records, target, method, seed):
  """(job key, record) of PPO's run of `seed` on `target` on `method`'s
  network, or None (none in the workdir, or `method` is PPO)."""
  if _is_ppo(method):
    return None
  for key, record in records:
    if (record['target'] == target and _is_ppo(record['method'])
        and _network(record['method']) == _network(method)
        and seed in record['seeds']):
      return key, record
  return None


def _rebuilt(workdir, record, path):
  """The job's agent built again from its record, with its sources, and
  restored from its checkpoint."""
  # pylint: disable=import-outside-toplevel
  import ml_collections
  from launch.sweep import experiment as experiment_lib
  from launch.sweep import jobs as jobs_lib
  with open(os.path.join(workdir, 'config.json')) as f:
    config = json.load(f)
  built = experiment_lib.build(ml_collections.ConfigDict(
      {k: v for k, v in config.items()
       if k not in ('source_sha256', 'command')}))
  job = built.job(record['target'], record['method'], tuple(record['seeds']))
  agent = jobs_lib.make_agent(job, config,
                              experiment_lib.task_info(record['target']))
  agent.restore(path)
  return agent


def load_agent(workdir, key, record):
  """The job's trained agent, to act with.

  A shipped method is PPO underneath and restores into one
  (`agents.evaluate.load_policy`). A plug-in (`module:Name`) may act its
  own way, so it is built again from the job's record, with its sources,
  and restored; where that cannot be done (its module or sources are
  gone), its checkpoint is restored into a PPO, with a line saying so.

  Raises:
    ValueError: one line, where the job has no checkpoint or none that
      restores.
  """
  path = os.path.join(workdir, 'checkpoints', key + '.pt')
  if not os.path.isfile(path):
    raise ValueError(f"{path} is missing: the job's model is needed to "
                     'watch it.')
  why = None
  if ':' in record['method']:
    try:
      return _rebuilt(workdir, record, path)
    except Exception as err:  # pylint: disable=broad-except
      why = (str(err).strip().splitlines() or [type(err).__name__])[0]
  try:
    agent = load_policy(path)[0]
  except Exception as err:  # pylint: disable=broad-except
    first = (str(err).strip().splitlines() or [type(err).__name__])[0]
    raise ValueError(f'{path} restores neither into its own agent '
                     f'({why}) nor into PPO ({first}).') from None
  if why:
    print(f'{record["method"]}: acting as PPO with its trained networks '
          f'(its own agent could not be built again: {why})', flush=True)
  return agent


def episode(agent, record, seed, time_limit, camera, size):
  """One deterministic episode of run `seed`: (frames, steps, success)."""
  domain, task = record['target'].split('/')
  env_seed = int(np.random.SeedSequence(EVAL_SEED + int(seed))
                 .generate_state(1)[0])
  kwargs = {'random': env_seed}
  if time_limit:
    kwargs['time_limit'] = time_limit
  env = hetero_suite.load(domain, task, task_kwargs=kwargs)
  spec = hetero_suite.state_spec(env)
  index = list(record['seeds']).index(seed)
  time_step = env.reset()
  frames = [env.physics.render(size, size, camera_id=camera)]
  steps = 0
  while not time_step.last():
    obs = np.zeros((agent.num_seeds, 1, spec.size))
    obs[index, 0] = spec.flatten(time_step.observation)
    if agents_core.accepts(agent.act, 'deterministic'):
      action = agent.act(obs, deterministic=True)
    else:
      action = agent.act(obs)
    time_step = env.step(np.asarray(action)[index, 0])
    steps += 1
    # After the step that ends the episode the physics is still the
    # episode's own: the next step would reset it.
    frames.append(env.physics.render(size, size, camera_id=camera))
  success = bool(env.task.success(env.physics))
  env.close()
  return frames, steps, success


def _titled(frames, title, outcome, success, steps):
  """The frames with a title bar: the method and seed, then the outcome
  from the episode's last step on."""
  from PIL import Image, ImageDraw, ImageFont  # pylint: disable=import-outside-toplevel
  font = ImageFont.load_default(size=13)
  out = []
  for t in range(steps + 1):
    frame = frames[min(t, len(frames) - 1)]
    image = Image.new('RGB', (frame.shape[1], frame.shape[0] + _TITLE_HEIGHT),
                      'white')
    image.paste(Image.fromarray(frame), (0, _TITLE_HEIGHT))
    draw = ImageDraw.Draw(image)
    draw.text((6, 2), title, fill='black', font=font)
    done = t >= len(frames) - 1
    draw.text((6, 18), outcome if done else f'step {t}',
              fill=('dimgray' if not done else
                    'darkgreen' if success else 'firebrick'), font=font)
    out.append(np.asarray(image))
  return out


def watch(workdir, target=None, method=None, run='median', output=None,
          camera='fixed', size=240):
  """Renders the chosen run (and PPO's beside it) to `output`; returns its
  path.

  Raises:
    ValueError: one line, for a bad workdir, target, method, run, camera,
      size or output, before anything is rendered.
  """
  if not os.path.isdir(workdir):
    raise ValueError(f'{workdir} is not a directory; give a workdir that '
                     'python -m launch.run trained.')
  if camera not in ('fixed', 'follow'):
    raise ValueError(f"Unknown camera {camera!r}; valid: fixed, follow.")
  if size < 16:
    raise ValueError(f'--size must be at least 16 pixels, got {size}.')
  records = _records(workdir)
  key, record, seed = choose(records, target, method, run)
  name = (f'{record["target"].replace("/", "_")}__'
          f'{record["method"].replace(":", "-")}__s{seed}.gif')
  if output is None:
    output = os.path.join(workdir, 'watch', name)
    os.makedirs(os.path.dirname(output), exist_ok=True)
  if rendering.check_output(output) not in ('.gif', '.mp4'):
    raise ValueError(f'--output={output} is neither a .gif nor a .mp4.')
  with open(os.path.join(workdir, 'config.json')) as f:
    time_limit = json.load(f).get('time_limit')
  panels = [(key, record)]
  beside = ppo_beside(records, record['target'], record['method'], seed)
  if beside is not None:
    panels.append(beside)
  rolled = []
  for panel_key, panel_record in panels:
    agent = load_agent(workdir, panel_key, panel_record)
    frames, steps, success = episode(agent, panel_record, seed, time_limit,
                                     camera, size)
    outcome = (f'goal at step {steps}' if success else
               f'time limit at step {steps}, no goal')
    rolled.append((frames, steps, f'{panel_record["method"]}  seed {seed}',
                   outcome, success))
  longest = max(r[1] for r in rolled)
  titled = [_titled(frames, title, outcome, success, longest)
            for frames, _, title, outcome, success in rolled]
  video = [np.concatenate(row, axis=1) for row in zip(*titled, strict=True)]
  rendering.save_frames(video, output, fps=25)
  return output
