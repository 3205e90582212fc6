"""The code version names the code (launch/sweep/code_version.py): two
edits of a dirty tree get two names, an untracked Python file (a plug-in
kept in the clone) counts and other untracked files do not, a plug-in's
module counts wherever it lives, an installed package is named by its
version and its files, and a checkpoint of a tree since edited is set
aside."""

import os
import subprocess

from launch.sweep import code_version as code_version_lib


def _repo(tmp_path):
  root = tmp_path / 'repo'
  root.mkdir()
  git = ['git', '-C', str(root), '-c', 'user.email=t@t', '-c', 'user.name=t']
  subprocess.run(git[:3] + ['init', '-q'], check=True)
  (root / 'a.py').write_text('x = 1\n')
  subprocess.run(git + ['add', 'a.py'], check=True)
  subprocess.run(git + ['commit', '-qm', 'c'], check=True)
  return root


def _version(root, plugins=()):
  code_version_lib.code_version.cache_clear()
  return code_version_lib.code_version(tuple(plugins), str(root))


def test_a_clean_checkout_is_its_commit_and_each_edit_has_its_own_name(
    tmp_path):
  root = _repo(tmp_path)
  clean = _version(root)
  assert len(clean) == 12 and '+' not in clean
  (root / 'a.py').write_text('x = 2\n')
  first = _version(root)
  (root / 'a.py').write_text('x = 3\n')
  second = _version(root)
  assert first.startswith(clean + '+dirty.') and second != first
  (root / 'a.py').write_text('x = 2\n')
  assert _version(root) == first  # The same edit, the same name.
  (root / 'a.py').write_text('x = 1\n')
  assert _version(root) == clean


def test_untracked_python_files_count_and_others_do_not(tmp_path):
  root = _repo(tmp_path)
  clean = _version(root)
  (root / 'notes.txt').write_text('a note')
  assert _version(root) == clean
  (root / 'my_agent.py').write_text('class A: pass\n')
  with_plugin = _version(root)
  assert with_plugin.startswith(clean + '+dirty.')
  (root / 'my_agent.py').write_text('class A: x = 1\n')
  assert _version(root) not in (clean, with_plugin)


def test_a_plugin_module_counts_wherever_it_lives(tmp_path):
  root = _repo(tmp_path)
  plugin = tmp_path / 'elsewhere' / 'mine.py'
  plugin.parent.mkdir()
  plugin.write_text('class Mine: pass\n')
  clean = _version(root)
  first = _version(root, [str(plugin)])
  assert first.startswith(clean + '+plugins.')
  plugin.write_text('class Mine: y = 2\n')
  assert _version(root, [str(plugin)]) != first
  # Found from the import path a method or a network names.
  import json.decoder  # pylint: disable=import-outside-toplevel
  assert code_version_lib.module_files(['json.decoder:JSONDecoder', 'ppo',
                                        'no_such_module:X']) == (
      os.path.abspath(json.decoder.__file__),)


def test_an_installed_package_is_its_version_and_its_files(tmp_path):
  site = tmp_path / 'site'
  (site / 'launch').mkdir(parents=True)
  (site / 'launch' / 'x.py').write_text('a = 1\n')
  first = _version(site)
  assert first.startswith('hetero-suite ') and '+' in first
  (site / 'launch' / 'x.py').write_text('a = 2\n')
  assert _version(site) != first


def test_a_checkpoint_of_a_dirty_tree_is_set_aside_after_an_edit(
    tmp_path, capsys):
  from tests.test_resume import _checkpoint, _job_and_config, _store  # pylint: disable=import-outside-toplevel
  from launch.sweep import resume  # pylint: disable=import-outside-toplevel
  root = _repo(tmp_path)
  (root / 'a.py').write_text('x = 2\n')
  before = _version(root)
  job, config = _job_and_config()
  workdir = tmp_path / 'wd'
  _checkpoint(workdir, job, config, before, 17)
  assert resume.read(_store(workdir), job, config, before)['episodes'] == 17
  (root / 'a.py').write_text('x = 3\n')  # Still dirty, but other code.
  after = _version(root)
  assert after != before and after.startswith(before.split('+')[0] + '+dirty.')
  assert resume.read(_store(workdir), job, config, after) is None
  assert 'the job restarts' in capsys.readouterr().out
