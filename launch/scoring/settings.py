"""Which config keys change a run's numbers: a workdir resumes only under
the same ones (`launch.sweep.workdir`), and the board combines only inputs
that agree on them (`launch.scoring.board_rows`)."""


# Config keys that change no run's numbers: how runs are executed, and which
# runs exist (a run is keyed by target, method and seed). A workdir may be
# resumed, or extended with more targets, methods or seeds, under other
# values of these; every other key must match. Where the source models lie
# (`sources_dir`) is one of them: what they are is `source_sha256`.
EXECUTION_KEYS = ('num_workers', 'seeds_per_job', 'targets', 'methods',
                  'num_seeds', 'seed_offset', 'export_sources',
                  'export_sources_to', 'command', 'sources_dir',
                  'tensorboard', 'checkpoint_seconds', 'checkpoint_dir',
                  'ray_max_retries', 'watch', 'evaluation_episodes')

# Keys added since workdirs were first written, with the value a workdir
# without them was made under: such a workdir resumes as before. Literal
# values ('clip' was `agents.sources.DEFAULT_CONSTANT_INPUTS` then), not the
# defaults of today, which may change; and the board reads them without torch.
LEGACY = {'agent': {}, 'protocol': 'gae', 'budget_unit': 'episodes',
          'ppo': {'bootstrap_truncation': True, 'loop': 'rollout',
                  'policy_head': 'gaussian', 'architecture': 'mlp'},
          'apgt': {'source_constants': 'clip'},
          'ptf': {'source_constants': 'clip'},
          # The baseline methods' sections, at their defaults: a workdir
          # made before they existed never ran those methods.
          'finetune': {'source': '',
                       'source_constants': 'clip'},
          # kickstart's source_constants came later: before it, its
          # sources saw fixed dims by the models' own rule, the default.
          'kickstart': {'beta': 0.1, 'decay_updates': 10,
                        'source_constants': 'clip'},
          'source_policy': {'source': '',
                            'source_constants': 'clip'},
          'distill': {'weight': 0.1, 'source': '',
                      'source_constants': 'clip'},
          'shaping': {'weight': 1.0, 'source': '',
                      'source_constants': 'clip'},
          'modular': {'pretrained': ''}}


def result_config(config):
  """The keys that change a run's numbers (source hashes apart)."""
  out = {k: v for k, v in config.items()
         if k not in EXECUTION_KEYS + ('source_sha256',)}
  for key, value in LEGACY.items():
    if isinstance(value, dict):
      out[key] = dict(value, **(out.get(key) or {}))
    else:
      out.setdefault(key, value)
  return out
