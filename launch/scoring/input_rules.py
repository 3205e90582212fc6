"""The source-input rules compared (`launch.input_rules` writes the
table): which rule each target would choose from its shares, and each
rule's gain over PPO, from a study folder of one workdir per rule."""

import importlib.util
import json
import os
import shlex

import numpy as np

import baselines
from agents.sources import CONSTANT_INPUTS
from configs import base as base_config
from configs import protocols
from launch.scoring import claims
from launch.scoring import effects
from launch.scoring import inputs as inputs_lib
from launch.scoring import results as results_lib


PHASES = {'40%': 1, 'end': 4}


METHODS = ('apgt_a0.25', 'apgt_a0.5')


def choose(shares):
  """The rule the selection criterion picks (configs/base.py).

  Args:
    shares: {rule: {target: share of the right sources in the phase holding
      episode 500}}, every rule over the same targets.

  Returns:
    (rule, {rule: (targets above 0.5, mean share)}).

  Raises:
    ValueError: for no rules, an unknown rule, or rules over other targets.
  """
  if not shares:
    raise ValueError('No rules to choose from.')
  unknown = sorted(set(shares) - set(CONSTANT_INPUTS))
  if unknown:
    raise ValueError(f'Unknown rules {unknown}; valid: '
                     f'{", ".join(CONSTANT_INPUTS)}.')
  targets = {frozenset(s) for s in shares.values()}
  if len(targets) != 1:
    raise ValueError('Every rule needs the same targets, got '
                     + '; '.join(f'{r}: {sorted(s)}' for r, s in
                                 shares.items()) + '.')
  score = {rule: (sum(v > 0.5 for v in s.values()),
                  float(np.mean(list(s.values()))))
           for rule, s in shares.items()}
  # Sorted by CONSTANT_INPUTS' order first, so that max's first maximum
  # breaks a full tie towards 'clip'.
  order = [r for r in CONSTANT_INPUTS if r in score]
  return max(order, key=lambda r: score[r]), score


# The repository root: a recorded command names its config file from it.
_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))


def _config_args(command):
  """(config file, its protocol suffix or None, {ppo key: value text}) of
  a `python -m launch.run` command line."""
  args = shlex.split(command)
  config_file, suffix, overrides = None, None, {}
  for i, arg in enumerate(args):
    name, has_value, value = arg.partition('=')
    if not has_value and i + 1 < len(args):  # `--flag value`, absl's too.
      value = args[i + 1]
    if name == '--config':
      config_file, _, suffix = value.partition(':')
      suffix = suffix or None
    elif name.startswith('--config.ppo.'):
      overrides[name[len('--config.ppo.'):]] = value
  return config_file, suffix, overrides


def _typed(default, text):
  """`text` as the type of `default`, as ml_collections' overrides read it."""
  if isinstance(default, bool):
    if text.lower() not in ('true', 'false', '1', '0'):
      raise ValueError(f'Cannot read {text!r} as a bool.')
    return text.lower() in ('true', '1')
  return type(default)(text) if default is not None else text


def command_ppo_config(command, protocol):
  """The PPO config (`config.ppo`, a dict) that `command` ran, rebuilt with
  this code's defaults (see the module docstring).

  Args:
    command: a recorded `python -m launch.run ...` line.
    protocol: the protocol the entry records; its values apply unless the
      command's config names another (`--config=FILE:PROTOCOL`).
  """
  config_file, suffix, overrides = _config_args(command)
  if suffix is None:
    # 'custom' applies no values of its own: the values came from the
    # default protocol of the day, this code's `protocols.DEFAULT`.
    suffix = protocol if protocol in protocols.PROTOCOLS and (
        protocol != 'custom') else protocols.DEFAULT
  path = config_file and os.path.join(_ROOT, config_file)
  if path and os.path.isfile(path):
    spec = importlib.util.spec_from_file_location('_recorded_config', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ppo = dict(module.get_config(suffix).ppo)
  else:
    # A config file outside this repository: its experiment derives from
    # the base config, as every shipped one does.
    ppo = dict(base_config.get_config(suffix).ppo)
  for key, text in overrides.items():
    ppo[key] = _typed(ppo.get(key), text)
  return ppo


def _entry_ppo_config(entry):
  """The PPO config an entry of a report ran, or None where it records no
  command."""
  commands = entry.get('commands') or []
  return (command_ppo_config(commands[0], entry.get('protocol'))
          if commands else None)


def _seeds_text(seeds):
  """0-19 for a run of consecutive seeds, else the list."""
  if seeds and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
    return f'{seeds[0]}-{seeds[-1]}'
  return str(list(seeds))


def _ppo_reference(experiment, protocol, results, ppo_config=None):
  """The shipped PPO results of `experiment` under `protocol`, checked
  against the workdir's `results`: the same episodes, time limit and
  protocol, the seeds of PPO's runs on every target (the gains pair run k
  of a method with PPO's run k), and the PPO config, num_envs with it.

  Args:
    ppo_config: the study's PPO config (a workdir's `config.json` `ppo`);
      None: rebuilt from each result's recorded command.

  Raises:
    ValueError: one line naming the target and what differs.
  """
  path = inputs_lib.reference_path(experiment, protocol)
  with open(path) as f:
    ppo = [r for r in json.load(f)['results'] if r['method'] == 'ppo']
  for r in results:
    for p in ppo:
      if p['target'] != r['target']:
        continue
      if (p['episodes'], p.get('time_limit'), p.get('protocol')) != (
          r['episodes'], r.get('time_limit'), r.get('protocol')):
        raise ValueError(
            f'{r["target"]}: the workdir ran {r["episodes"]} episodes of '
            f'{r.get("time_limit")} s under {r.get("protocol")}, the PPO '
            f'reference {path} {p["episodes"]} of {p.get("time_limit")} s '
            f'under {p.get("protocol")}.')
      ours, theirs = results_lib.entry_seeds(r), results_lib.entry_seeds(p)
      if ours != theirs:
        raise ValueError(
            f'{r["target"]}: the workdir\'s {r["method"]} ran seeds '
            f'{_seeds_text(ours)}, the PPO reference {path} seeds '
            f'{_seeds_text(theirs)}; the gains pair run k of both.')
      study = ppo_config if ppo_config is not None else _entry_ppo_config(r)
      reference = _entry_ppo_config(p)
      if study is None or reference is None:
        continue  # No recorded command to rebuild it from (docstring).
      # Keys on one side only are a field added to PPOConfig between the
      # two runs, which neither side set.
      differ = sorted(k for k in set(study) & set(reference)
                      if study[k] != reference[k])
      if differ:
        raise ValueError(
            f'{r["target"]}: the workdir\'s PPO config differs from the PPO '
            f'reference {path}\'s in '
            + ', '.join(f'{k} ({study[k]!r} vs {reference[k]!r})'
                        for k in differ) + '.')
  return ppo


def _workdir_ppo_config(path):
  """A workdir's recorded PPO config; None for a report.json."""
  config_path = os.path.join(path, 'config.json')
  if not os.path.isfile(config_path):
    return None
  with open(config_path) as f:
    return json.load(f).get('ppo')


def gather(study_dir):
  """{rule: results of its workdirs with PPO's reference beside them}.

  Raises:
    ValueError: for a directory without rule folders, or a folder that is
      not a finished workdir.
  """
  rules = [r for r in CONSTANT_INPUTS
           if os.path.isdir(os.path.join(study_dir, r))]
  if not rules:
    raise ValueError(f'{study_dir} holds none of the rule folders '
                     f'{", ".join(CONSTANT_INPUTS)}.')
  out = {}
  for rule in rules:
    results = []
    for name in sorted(os.listdir(os.path.join(study_dir, rule))):
      path = os.path.join(study_dir, rule, name)
      if not os.path.isdir(path) and not name.endswith('.json'):
        continue
      experiment = name[:-len('.json')] if name.endswith('.json') else name
      _, own, _, _ = inputs_lib.load_input(path)
      protocol = inputs_lib.workdir_protocol(path) or own[0]['protocol']
      results += [r for r in own if r['method'] != 'ppo']
      results += _ppo_reference(experiment, protocol, own,
                                _workdir_ppo_config(path))
    out[rule] = results
  return out


def gains(results, method, targets):
  """{phase: (difference, lo, hi)} of `method` minus PPO, averaged over
  `targets` (one target: that target's own), paired bootstrap (the runs'
  seeds checked to match, `effects.difference`)."""
  return {name: effects.difference(results, method, targets, k, paired=True)
          for name, k in PHASES.items()}


def study(study_dir, method='apgt_a0.5'):
  """`study_of` the workdirs under `study_dir` (`gather`)."""
  return study_of(gather(study_dir), method)


def study_of(by_rule, method='apgt_a0.5'):
  """The study's json data: per rule and method, per target and table,
  the selection share and the gains; and the rule `choose` picks on
  `method`.

  Args:
    by_rule: {rule: results (`results.build_results` entries) of the
      methods and of PPO on the same targets}.
  """
  tables = {name: spec['targets']
            for name, spec in baselines.paper_tables().items()}
  data = {'method': method, 'rules': {}}
  shares = {}
  for rule, results in by_rule.items():
    data['rules'][rule] = {}
    for m in sorted({r['method'] for r in results} & set(METHODS)):
      rows = {row['target']: row for row in claims.selection(results,
                                                             method=m)}
      cells = {}
      for target in sorted(rows):
        cells[target] = {'share': rows[target]['share'],
                         'right_sources': rows[target]['right_sources'],
                         'gains': gains(results, m, [target])}
      table_gains = {name: gains(results, m, targets)
                     for name, targets in tables.items()
                     if all(t in rows for t in targets)}
      data['rules'][rule][m] = {'targets': cells, 'tables': table_gains}
      if m == method:
        shares[rule] = {t: c['share'] for t, c in cells.items()}
    sha = {k: v for r in results for k, v in
           (r.get('source_sha256') or {}).items()}
    data['rules'][rule]['source_sha256'] = dict(sorted(sha.items()))
  rule, score = choose(shares)
  data['chosen'] = rule
  data['score'] = {r: {'targets_above_half': n, 'mean_share': s}
                   for r, (n, s) in score.items()}
  return data
