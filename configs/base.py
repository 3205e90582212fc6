"""The base config every experiment of the paper derives from.

Override any field on the command line:
    python -m launch.run --config=configs/insert4.py --config.num_seeds=5

Two of the benchmark's own free choices change what it says about the
paper's method: which source models a protocol uses, and how a source sees
the state dims it never saw vary (`apgt.source_constants`). Both are
decided by criteria that are not the transfer gain, written here before
the transfer runs that apply them:
- Sources: a protocol uses the shipped set (`baselines/sources/`, trained
  under GAE; `baselines/sources/paper/`, under the paper protocol) whose
  critics explain the most variance of their own returns: the mean over
  its sources of `quality.own.critic_explained_variance` in its
  `sources.json` (`python -m launch.sources_quality`; eq. (12) uses
  nothing of a source but its critic), among the sets whose every source
  reaches a deterministic success of at least 0.8 on its own task.
  Measured, the GAE set explains 0.82 on average (0.64-0.92) and the paper
  set 0.58 (0.34-0.80), both above 0.8 in success: the criterion picks the
  GAE-trained set for both protocols, and `sources_dir` empty means it
  (`baselines.default_sources_dir`);
  `--config.sources_dir=baselines/sources/paper` selects the other.
- Input rule: the default is the rule under which apgt_a0.5 (20 runs, the
  chosen sources, the default protocol) selects the paper's right sources
  (G1 for g, G1 or G4 for g': Figs. 9, 13, 17 and 21) with a share above
  0.5 in the phase holding episode 500 on the most of the eight targets of
  Tables III and IV (`launch.claims`' selection rows); a tie goes to the
  higher mean share over the eight, and a tie in that to 'clip', the
  literal rule. Measured (`python -m launch.input_rules
  baselines/input_rules`, 20 runs per rule and target): every rule selects
  the right sources on all eight targets (shares 0.51-1.00), and the mean
  share breaks the tie: 'clip' 0.95, 'mean' 0.85, 'centre' 0.85. The
  default is 'clip' (`agents.sources.DEFAULT_CONSTANT_INPUTS`), for every
  agent that reads sources.
"""

import ml_collections
from ml_collections import config_dict

from agents.ppo.config import PPOConfig
from agents.sources import DEFAULT_CONSTANT_INPUTS
from agents.ptf.agent import PTFOptions
from configs import protocols

# The paper's six methods (Sec. IV-A): PPO, the proposed agent at four
# transfer weights alpha (eq. 13), and PTF.
PAPER_METHODS = 'ppo,apgt_a0.25,apgt_a0.5,apgt_a0.75,apgt_a1,ptf'
SOURCES = 'reacher2/G1,reacher2/G2,reacher2/G3,reacher2/G4'
# The targets of Tables III and IV (configs/reacher3.py, ..., insert4.py):
# the leaderboard's paper tier (configs/tier.py).
PAPER_TARGETS = ('reacher3/g', 'reacher3/g_prime', 'reacher4/g',
                 'reacher4/g_prime', 'insert3/g', 'insert3/g_prime',
                 'insert4/g', 'insert4/g_prime')
# The transfer ladder's extra sources (configs/ladder.py): smaller inserts
# on the targets' own goals, so that a source that knows the wall exists.
LADDER_SOURCES = 'insert3/g,insert3/g_prime,insert4/g,insert4/g_prime'


def get_config(protocol=protocols.DEFAULT):
  """Returns the base config under `protocol` (see configs/protocols.py)."""
  config = ml_collections.ConfigDict()
  config.name = 'base'  # Experiment name; the default workdir's name.
  # The protocol (configs/protocols.py): 'paper' (the default: one-step TD
  # advantages and critic targets, eqs. 7, 11, 12, 15), 'gae' (GAE(0.95),
  # CleanRL's PPO) or 'custom'. Pick it with --config=<file>:<protocol>.
  config.protocol = protocols.DEFAULT
  config.targets = 'reacher3/g'  # Comma-separated target task ids.
  config.sources = SOURCES  # Comma-separated source task ids (Sec. IV-B).
  # Directory of the source models, one `<domain>_<task>.pt` per source;
  # empty: the shipped set the criterion above picks for the protocol
  # (`baselines.default_sources_dir`: baselines/sources/, trained under GAE,
  # for every protocol); baselines/sources/paper/ holds the set trained
  # under the paper protocol.
  config.sources_dir = ''
  config.methods = PAPER_METHODS  # Comma-separated method names.
  config.num_seeds = 20  # Independent runs per method and target (paper: 20).
  config.seed_offset = 0  # Runs use seeds seed_offset .. + num_seeds - 1.
  config.episodes = 1000  # Learning episodes per run.
  # What `episodes` counts: 'episodes' (environment episodes) or 'updates'
  # (collect-and-update iterations, Algorithm 1's counter e; one env per
  # run, as the authors protocol has).
  config.budget_unit = 'episodes'
  config.time_limit = 2.0  # Seconds per episode (100 control steps).
  # Runs per job: a (target, method) pair's runs train batched in one
  # process; 0 puts all of them in one job.
  config.seeds_per_job = 0
  config.num_workers = 2  # Local worker processes (2: a 2-core machine).
  # Write TensorBoard event files while training: per run, each episode's
  # return and success, each update's losses and selected source, under
  # <workdir>/tensorboard/ (launch/sweep/tensorboard_log.py; local launcher only).
  # Needs the extra: pip install -e '.[tensorboard]'. It changes no number:
  # a workdir made with it resumes without it, and vice versa.
  config.tensorboard = False
  # At the sweep's end, a GIF of each method's median run on each target,
  # beside PPO's of the same seed (python -m launch.watch), linked from the
  # report. It changes no number.
  config.watch = False
  # At the sweep's end, each run's deterministic policy (its mean action) on
  # this many fresh episodes (launch/sweep/evaluation.py; 0: none), as a
  # section of the report. It changes no number of the training.
  config.evaluation_episodes = 0
  # Mid-job checkpoints: a running job writes its whole state (agent, envs,
  # loop, records so far) to checkpoint_dir at an update boundary about
  # this often, so a stop (Ctrl-C, SIGTERM, SIGKILL, a lost Ray worker)
  # loses at most this much of a job's work and the rerun (or Ray's retry)
  # continues it bit for bit (launch/sweep/resume.py). 0 writes none. It
  # changes no number.
  config.checkpoint_seconds = 60.0
  # Where: empty for <workdir>/resume; on Ray, a directory every node
  # mounts or a URI pyarrow opens (file://, s3://, gs://), checked before
  # any job starts (launch/sweep/storage.py). One sweep's own.
  config.checkpoint_dir = ''
  # Ray: how often a task whose worker or node was lost is retried (it
  # resumes from its checkpoint); a job that raises is not retried.
  config.ray_max_retries = 3
  # After training, export each target's best PPO run (by deterministic
  # success on 100 fresh episodes) as a source model (configs/sources.py).
  config.export_sources = False
  # Where to export them; empty: <workdir>/sources. A model outside the
  # workdir (such as the shipped baselines/sources) is only replaced with
  # the launcher's --overwrite flag.
  config.export_sources_to = ''
  # PPO's settings (Table II; agents/ppo/config.py documents each), shared
  # by every method built on PPO. ppo.architecture: 'mlp' (Table II's), or
  # 'smp' / 'transformer' (one network over the arm's links, docs/agents.md).
  config.ppo = ml_collections.ConfigDict(PPOConfig().to_dict())
  # The proposed agent (Sec. III).
  config.apgt = ml_collections.ConfigDict({
      'archive_size': 1024,  # K, latest target states kept (Alg. 2).
      'advantage': 'gae',  # 'gae' (blend TD errors, then GAE) or 'one_step'.
      # How a source sees target values of dims it never saw vary (a fixed-
      # goal source's goal dims): 'clip' (the default: its normaliser, as
      # trained: any other goal hits the +-10 clip), 'mean' (at its own
      # value) or 'centre' (minus its mean, unscaled and unclipped: as a
      # source trained without normalisation); see agents/sources.py and
      # docs/results.md.
      'source_constants': DEFAULT_CONSTANT_INPUTS,
  })
  # PTF (Yang et al. 2020), defaults from the authors' code; see
  # agents/ptf/agent.py:PTFOptions for where each comes from.
  # ptf.source_constants: as apgt.source_constants ('mean', 'clip' or
  # 'centre'), for the source policies.
  ptf = {k: v for k, v in PTFOptions().__dict__.items() if k != 'xi'}
  config.ptf = ml_collections.ConfigDict(ptf)
  config.ptf.xi = config_dict.placeholder(float)  # None: adaptive margin.
  # The baseline transfer methods (docs/agents.md), each a section of its
  # method's name. A `source` key names one of `config.sources` (e.g.
  # 'reacher2/G1'); '' chooses per run by eq. (10). `source_constants` is
  # as apgt.source_constants ('mean', 'clip' or 'centre').
  # finetune (agents/finetune): start from a source by weight surgery,
  # then plain PPO.
  config.finetune = ml_collections.ConfigDict({
      # The source every run starts from; '': eq. (10) on the first
      # rollout, whose returns stand in for the untrained target critic.
      'source': '',
      # How the transplanted networks see fixed dims.
      'source_constants': DEFAULT_CONSTANT_INPUTS,
  })
  # kickstart (agents/kickstart): the docs/plugins.md example, registered
  # (but its update 0 selects on the rollout's returns, not the fresh
  # critic).
  config.kickstart = ml_collections.ConfigDict({
      'beta': 0.1,  # First weight of || mean - mean_S ||^2 in the loss.
      'decay_updates': 10,  # Updates until the weight decays to 0.
      'source_constants': DEFAULT_CONSTANT_INPUTS,  # How it sees fixed dims.
  })
  # source_policy (agents/source_policy): a source's clipped mean action,
  # zero-shot, never learning: the floor of what the sources are worth.
  config.source_policy = ml_collections.ConfigDict({
      # The source every run acts with; '': eq. (10) on the first rollout.
      'source': '',
      'source_constants': DEFAULT_CONSTANT_INPUTS,  # How it sees fixed dims.
  })
  # distill (agents/distill): PPO + weight * H(pi_S, pi_theta), no decay.
  config.distill = ml_collections.ConfigDict({
      'weight': 0.1,  # The fixed distillation weight (kickstart's first).
      # The source every run distils from; '': eq. (10) at every update.
      'source': '',
      'source_constants': DEFAULT_CONSTANT_INPUTS,  # How it sees fixed dims.
  })
  # shaping (agents/shaping): PPO on r + weight * (gamma phi(s') - phi(s)),
  # phi the selected source's critic (potential-based, Ng et al. 1999).
  config.shaping = ml_collections.ConfigDict({
      'weight': 1.0,  # w; 1 is the textbook F = gamma phi(s') - phi(s).
      # The source whose critic is phi; '': eq. (10) on the first rollout.
      'source': '',
      'source_constants': DEFAULT_CONSTANT_INPUTS,  # How it sees fixed dims.
  })
  # The pretrained modular methods (agents/modular: modular_zeroshot_smp,
  # modular_finetune_transformer, ...). ppo_smp and ppo_transformer are
  # PPO with that architecture; any method takes --config.ppo.architecture.
  config.modular = ml_collections.ConfigDict({
      # A pretrained model file (python -m launch.pretrain); '': the shipped
      # one trained on this experiment's sources (baselines/modular/).
      'pretrained': '',
  })
  # The section handed as `options` to any other agent (registered, or
  # named by import path) whose factory takes `options`. Set a key with
  # --config.agent.KEY=VALUE where the factory declares it (a
  # default_config(), or an options dataclass as its `options` parameter's
  # annotation or default: agents.core.declared_options), or declare the
  # keys in your own config file.
  config.agent = ml_collections.ConfigDict()
  return protocols.apply(config, protocol)
