"""Adds a tier sweep's rows to the shipped reference scores.

    python -m baselines.splice WORKDIR [WORKDIR...] [--protocol=paper]

A workdir made by `configs/tier.py` holds a method's runs on every target
of a tier; the shipped references keep them one file per experiment
(`scores/paper_protocol/reacher3.json`, ... for the paper tier,
`scores/ladder.json` for the ladder). Each of the workdir's `report.json`
rows goes into the reference file that holds its target, with the
workdir's sweep records (command, commit, time) beside the file's own. A
(target, method) the file already has is refused: a reference row is
replaced only by moving the old one to `baselines/diagnostics/` first.
Files are written atomically, after every row has been checked.
"""

import json
import os
import sys

import baselines
from hetero_suite import atomic


def reference_files(protocol='paper'):
  """{target: path of the reference file that holds it} of a protocol:
  the paper tier's four experiments and the ladder."""
  folder = (os.path.join(baselines.SCORES_DIR, 'paper_protocol')
            if protocol == 'paper' else baselines.SCORES_DIR)
  ladder = 'ladder.json' if protocol == 'paper' else f'ladder_{protocol}.json'
  names = [f'{e}.json' for t in baselines.paper_tables().values()
           for e in t['experiments']]
  out = {}
  for path in [os.path.join(folder, n) for n in dict.fromkeys(names)] + [
      os.path.join(baselines.SCORES_DIR, ladder)]:
    with open(path) as f:
      for row in json.load(f)['results']:
        out[row['target']] = path
  return out


def splice(workdirs, protocol='paper'):
  """Adds every row of `workdirs`' reports to the reference files.

  Returns:
    {path: number of rows added}.

  Raises:
    ValueError: for a row of another protocol, a target no reference file
      holds, or a (target, method) a file has already.
  """
  where = reference_files(protocol)
  data, added = {}, {}
  for workdir in workdirs:
    with open(os.path.join(workdir, 'report.json')) as f:
      report = json.load(f)
    for row in report['results']:
      if row.get('protocol') != protocol:
        raise ValueError(f'{workdir}: {row["method"]} on {row["target"]} is '
                         f'of protocol {row.get("protocol")!r}, not '
                         f'{protocol!r}.')
      path = where.get(row['target'])
      if path is None:
        raise ValueError(f'{workdir}: no reference file holds '
                         f'{row["target"]}; valid: {", ".join(sorted(where))}.')
      if path not in data:
        with open(path) as f:
          data[path] = json.load(f)
      have = {(r['target'], r['method']) for r in data[path]['results']}
      if (row['target'], row['method']) in have:
        raise ValueError(f'{os.path.relpath(path, baselines.SCORES_DIR)} has '
                         f'{row["method"]} on {row["target"]} already; move '
                         'it to baselines/diagnostics/ first.')
      data[path]['results'].append(row)
      if added.get(path, 0) == 0 or report.get('sweeps'):
        sweeps = data[path].setdefault('sweeps', [])
        sweeps.extend(s for s in report.get('sweeps', []) if s not in sweeps)
      added[path] = added.get(path, 0) + 1
  for path, payload in data.items():
    with atomic.atomic_open(path, 'w') as f:
      json.dump(payload, f, indent=1)
  return added


def main(argv):
  protocol = 'paper'
  workdirs = []
  for arg in argv[1:]:
    if arg.startswith('--protocol='):
      protocol = arg.partition('=')[2]
    else:
      workdirs.append(arg)
  if not workdirs:
    raise SystemExit('error: give the workdirs of tier sweeps '
                     '(python -m baselines.splice WORKDIR ...).')
  try:
    added = splice(workdirs, protocol)
  except (ValueError, OSError) as err:
    raise SystemExit(f'error: {err}') from None
  for path, n in added.items():
    print(f'{os.path.relpath(path, baselines.SCORES_DIR)}: {n} rows added')


if __name__ == '__main__':
  main(sys.argv)
