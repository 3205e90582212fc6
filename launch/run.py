"""The main job: `python -m launch.run --config=configs/insert4.py`.

Kept thin on purpose (as the flax examples' main.py): flags, then one call
into `launch.sweep.driver.run`. Every hyperparameter lives in the config; override
it with `--config.KEY=VALUE`.
"""

import os
import signal
import sys

# Ctrl-C before the sweep installs its own handling (`executors.
# interrupts_raise`): one line and the shell's 130. Nothing is running and
# nothing is written yet, so the process just ends; `os._exit`, because a
# KeyboardInterrupt raised inside the seconds of imports below would come
# out of whatever module was loading as a long traceback.
_INTERRUPT_MESSAGE = 'interrupted before the sweep started; nothing was trained'


def _interrupted(signum, frame):
  del frame
  os.write(2, f'{_INTERRUPT_MESSAGE}\n'.encode())
  os._exit(128 + signum)


if __name__ == '__main__':
  # First thing, before the heavy imports; only for the command, so that
  # importing this module (the tests do) leaves the importer's Ctrl-C alone.
  signal.signal(signal.SIGINT, _interrupted)

import ast  # noqa: E402
import difflib  # noqa: E402
import importlib.util  # noqa: E402
import re  # noqa: E402

from absl import app  # noqa: E402
from absl import flags  # noqa: E402
from ml_collections import config_flags  # noqa: E402

# Imported before absl parses flags, so that the dm_control and MuJoCo
# import-time INFO lines stay out of the output. The variables the user set
# are read first: importing the suite picks a headless GL backend.
_USER_ENV = dict(os.environ)
from launch.sweep import export  # noqa: E402
from launch.scoring import shipped  # noqa: E402
from launch.sweep import driver as sweep  # noqa: E402
from launch.sweep import workdir as workdir_lib  # noqa: E402
from launch.sweep import methods as methods_lib  # noqa: E402
from agents import core as agents_core  # noqa: E402

_CONFIG = config_flags.DEFINE_config_file(
    'config', None, 'Experiment config file, e.g. configs/insert4.py.',
    lock_config=True)
_WORKDIR = flags.DEFINE_string(
    'workdir', None, 'Where runs, checkpoints and the report go (default: '
    'workdir/<config name>). Rerunning resumes.')
_LAUNCHER = flags.DEFINE_enum('launcher', 'local', ['local', 'ray'],
                              'Run jobs on local processes or on Ray.')
_RAY_ADDRESS = flags.DEFINE_string(
    'ray_address', None, 'Ray cluster address, e.g. 127.0.0.1:6379; '
    'default: a local Ray started for the run.')
_OVERWRITE = flags.DEFINE_bool(
    'overwrite', False, 'Let an export of source models '
    '(config.export_sources) replace models outside the workdir, such as '
    'the shipped baselines/sources.')


def _one_line(err):
  lines = [line.strip() for line in str(err).splitlines() if line.strip()]
  return ' '.join(lines).strip('"')


def _load_config(spec):
  """The config of `--config=PATH[:ARG]` as ml_collections loads it, or
  None where it does not load (only to word an error, so never raises)."""
  path, *arg = spec.split(':', 1)
  try:
    module_spec = importlib.util.spec_from_file_location('_probe', path)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    return module.get_config(*arg)
  except Exception:  # Whatever the failure: no config to look into.
    return None


def _unknown_key(err, argv):
  """`unknown config key ppo.lrr; did you mean ppo.lr?` from ml_collections'
  KeyError, whose text comes repr-escaped, possibly more than once."""
  text = str(err)
  for _ in range(4):
    text = text.replace("\\'", "'").replace('\\n', '\n')
  names = re.findall(r"'([^'\n]+)'", text)
  key = names[0] if names else text.strip('\'"')
  path = key
  config_spec = None
  for arg in argv:
    match = re.match(r'--config\.([\w.]+)=', arg)
    if match and match.group(1).split('.')[-1] == key:
      path = match.group(1)
    if arg.startswith('--config='):
      config_spec = arg[len('--config='):]
  message = f'unknown config key {path}'
  suggestion = re.search(r'Did you mean "([^"]+)"', text)
  if suggestion:
    parent = path.rpartition('.')[0]
    message += f'; did you mean {parent + "." if parent else ""}' \
               f'{suggestion.group(1)}?'
  if path.startswith('agent.') and not suggestion:
    # config.agent is empty in the shipped configs, filled by a plugin's own
    # config file: say so only where it is empty, else name its keys.
    config = _load_config(config_spec) if config_spec else None
    agent = config.get('agent') if config is not None else None
    if agent:
      return message + f' (config.agent has {", ".join(sorted(agent))})'
    return message + (' (config.agent is empty until your config file '
                      'declares its keys; see docs/plugins.md)')
  # Every experiment config derives from configs/base.py, which documents
  # every key; the file given may set none of them itself.
  return message + (' (configs/base.py lists and documents the valid '
                    'keys)')


def _shipped_configs():
  """`configs/NAME.py for NAME in base, insert3, ...` (in the package)."""
  return (f'configs/NAME.py for NAME in {", ".join(shipped.config_names())}'
          f', in {shipped.ROOTS["configs"]}')


def shipped_config(argv):
  """argv with `--config=configs/NAME.py[:ARG]` pointing at the installed
  package's shipped config when no such file lies under the current folder,
  so the docs' commands run from any folder; a path that exists here wins.
  `--config.sources_dir=baselines/...` likewise.

  Raises:
    ValueError: for a config file that exists nowhere, naming it and the
      shipped configs.
  """
  # absl's `--config PATH` as `--config=PATH`, so one form is looked at.
  joined, rest = [], list(argv)
  while rest:
    arg = rest.pop(0)
    joined.append(f'--config={rest.pop(0)}' if arg == '--config' and rest
                  else arg)
  out = []
  for arg in joined:
    name, eq, value = arg.partition('=')
    if eq and name == '--config':
      path, colon, config_arg = value.partition(':')
      found = shipped.resolve(path)
      if not os.path.isfile(found):
        raise ValueError(f'no config file {path} under {os.getcwd()} nor '
                         f'among the shipped ones ({_shipped_configs()})')
      arg = f'--config={found}{colon}{config_arg}'
    elif eq and name == '--config.sources_dir' and value:
      arg = f'{name}={shipped.resolve(value)}'
    out.append(arg)
  return out


_AGENT = '--config.agent.'
# The command line as given, for the record of the runs.
_COMMAND_ARGV = list(sys.argv)


def _split_agent_options(argv):
  """argv without the `--config.agent.KEY=VALUE` flags whose KEY the config
  file's `agent` section lacks (ml_collections would refuse them), and
  those as {KEY: VALUE}: a plug-in's declared options, set after parsing
  (`_apply_agent_options`)."""
  spec = next((a[len('--config='):] for a in argv
               if a.startswith('--config=')), None)
  loaded = _load_config(spec) if spec else None
  present = set((loaded.get('agent') or {}) if loaded is not None else ())
  rest, extra = [], {}
  for arg in argv:
    name, eq, value = arg.partition('=')
    key = name[len(_AGENT):] if name.startswith(_AGENT) else ''
    if eq and key and '.' not in key and key not in present:
      extra[key] = value
    else:
      rest.append(arg)
  return rest, extra


def _typed(key, text, default):
  """`text` as a value of `default`'s type (a bool from true/false)."""
  try:
    if isinstance(default, bool):
      return {'true': True, 'false': False}[text.strip().lower()]
    if isinstance(default, (int, float, str)):
      return type(default)(text)
    return ast.literal_eval(text)
  except (KeyError, ValueError, SyntaxError):
    kind = type(default).__name__
    raise SystemExit(f'error: bad config override agent.{key}={text}: '
                     f'expected a{"n" if kind[0] in "aeiou" else ""} {kind}, '
                     f'like the default {default!r}') from None


def _agent_hint(key, section, declared, owners):
  """What an unknown `agent.KEY` could have meant: a close key, the keys
  the config or a plug-in declares, or how to declare them."""
  close = difflib.get_close_matches(key, sorted(set(section) | set(declared)),
                                    n=1)
  if close:
    return f'; did you mean agent.{close[0]}?'
  if section:
    return f' (config.agent has {", ".join(sorted(section))})'
  if declared:
    return f' ({", ".join(owners)} declares {", ".join(sorted(declared))})'
  return (' (config.agent is empty until your config file declares its '
          'keys, or a plug-in of config.methods does: a default_config() or '
          'an options dataclass; see docs/plugins.md)')


def _apply_agent_options(config, extra):
  """Sets the `--config.agent.KEY=VALUE` the config file did not declare,
  for keys a plug-in of `config.methods` declares
  (`agents.core.declared_options`); any other is one line."""
  if not extra:
    return
  declared, owners = {}, []
  for name in (m.strip() for m in config.methods.split(',')):
    if not name or ':' not in name.split('@')[0]:
      continue  # The paper's methods have their own sections.
    try:
      found = agents_core.declared_options(methods_lib.parse(name).factory)
    except ValueError as err:
      raise SystemExit(f'error: {err}') from None
    declared.update(found)
    owners += [name] if found else []
  for key, text in extra.items():
    if key not in declared:
      raise SystemExit(f'error: unknown config key agent.{key}'
                       + _agent_hint(key, config.agent, declared, owners))
    with config.unlocked():
      config.agent[key] = _typed(key, text, declared[key])


def _no_config():
  return ('error: give --config, e.g. python -m launch.run '
          f'--config=configs/reacher3.py (shipped: {_shipped_configs()})')


def _parse_flags(argv):
  """absl's flag parsing, with bad flags or config keys as one line."""
  try:
    argv = shipped_config(argv)
  except ValueError as err:
    raise SystemExit(f'error: {err}') from None
  given = any(a == '--config' or a.startswith('--config=') for a in argv)
  argv, agent_options = _split_agent_options(argv)
  # ml_collections finds the overrides in sys.argv itself: those set after
  # parsing leave it (the recorded command keeps them, `_COMMAND_ARGV`).
  sys.argv[:] = [a for a in sys.argv if a.partition('=')[0] not in {
      _AGENT + key for key in agent_options}]
  try:
    parsed = flags.FLAGS(argv)
  except OSError as err:  # A config file that is missing or fails to load.
    raise SystemExit(f'error: cannot load --config: {_one_line(err)}'
                     ) from None
  except flags.Error as err:
    if not given:  # `--config.num_seeds=1` alone, say: the file is missing.
      raise SystemExit(_no_config()) from None
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    if any(line.startswith('Traceback') for line in lines):
      # A config file's get_config raised: its last line says why.
      raise SystemExit(f'error: cannot load --config: {lines[-1]}') from None
    raise SystemExit(f'error: {_one_line(err)}') from None
  except (AttributeError, KeyError) as err:
    # ml_collections' error for an unknown key in --config.KEY=VALUE.
    if not given:
      raise SystemExit(_no_config()) from None
    raise SystemExit(f'error: {_unknown_key(err, argv)}') from None
  except (TypeError, ValueError) as err:
    raise SystemExit(f'error: bad config override: {_one_line(err)}'
                     ) from None
  if _CONFIG.value is None:  # absl's own check would give no example.
    raise SystemExit(_no_config())
  _apply_agent_options(_CONFIG.value, agent_options)
  return parsed


def main(argv):
  if len(argv) > 1:
    raise SystemExit(f'error: unexpected arguments {argv[1:]}')
  try:
    config = _CONFIG.value
    _ = config.name  # Loading is lazy: this raises if the file failed.
  except OSError as err:  # A config file that is missing or fails to load.
    raise SystemExit(f'error: cannot load --config: {_one_line(err)}'
                     ) from None
  command = sweep.default_command(_COMMAND_ARGV[1:],
                                  sweep.recorded_env(_USER_ENV))
  try:
    report = sweep.run(config, _WORKDIR.value, _LAUNCHER.value,
                       _RAY_ADDRESS.value, overwrite=_OVERWRITE.value,
                       command=command)
  except ValueError as err:
    # One line, a non-zero exit, no traceback.
    raise SystemExit(f'error: {err}') from None
  except sweep.Interrupted as err:
    # One line and the shell's status for the signal (130 for Ctrl-C, 143
    # for SIGTERM); the workers are gone, the finished runs kept.
    print(f'interrupted: {err.message}', file=sys.stderr, flush=True)
    sys.exit(err.exit_status)
  global _INTERRUPT_MESSAGE
  _INTERRUPT_MESSAGE = f'interrupted after the sweep; its report: {report}'
  print(f'report: {report}')
  print(f'plots: {os.path.join(os.path.dirname(report), "curves.png")}')
  if config.export_sources:
    workdir = _WORKDIR.value or workdir_lib.default_workdir(config)
    print(f'sources: {export.export_dir(config, workdir)}')


if __name__ == '__main__':
  try:
    app.run(main, flags_parser=_parse_flags)
  except KeyboardInterrupt:  # A backstop: `_interrupted` ends it before.
    print('interrupted before the sweep started; nothing was trained',
          file=sys.stderr)
    sys.exit(130)
