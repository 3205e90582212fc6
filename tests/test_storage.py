"""The checkpoint stores (`launch.sweep.storage`): a directory and a URI
through pyarrow hold the same files the same way, each written whole; bad
locations get one line; a store is one sweep's own; and the checkpoint
functions of `launch.sweep.resume` work the same over either."""

import importlib.util
import pickle
import sys

import pytest

from launch.sweep import resume
from launch.sweep import storage


def _stores(tmp_path):
  out = [storage.open_store(str(tmp_path / 'dir'))]
  if _has_pyarrow():  # The `ray` extra brings it.
    out.append(storage.open_store(f'file://{tmp_path}/uri'))
  return out


def _has_pyarrow():
  return importlib.util.find_spec('pyarrow') is not None


def test_both_stores_write_read_list_and_remove(tmp_path):
  stores = _stores(tmp_path)
  assert [type(s).__name__ for s in stores][0] == 'Directory'
  for store in stores:
    assert store.read('a.pt') is None and not store.exists('a.pt')
    assert store.names() == []  # Nothing there yet, not even the folder.
    store.write('a.pt', b'one')
    store.write('a.pt', b'two')  # Replaced whole.
    store.write('b.json', b'{}')
    assert store.read('a.pt') == b'two' and store.exists('b.json')
    # No partial file is left by a write.
    assert store.names() == ['a.pt', 'b.json']
    store.remove('a.pt')
    store.remove('a.pt')  # Removing what is gone is no error.
    assert store.names() == ['b.json']
    # A Ray task gets the store with its job: its location, not an open
    # file system.
    copy = pickle.loads(pickle.dumps(store))
    assert copy.location == store.location and copy.read('b.json') == b'{}'


def test_a_uri_store_names_its_files_by_uri(tmp_path):
  pytest.importorskip('pyarrow')
  store = storage.open_store(f'file://{tmp_path}/uri/')
  assert store.describe('a.pt') == f'file://{tmp_path}/uri/a.pt'
  assert storage.open_store(str(tmp_path)).describe('a.pt') == str(
      tmp_path / 'a.pt')


def test_bad_locations_get_one_line(tmp_path, monkeypatch):
  with pytest.raises(ValueError, match='checkpoint_dir is empty'):
    storage.open_store('  ')
  pytest.importorskip('pyarrow')
  with pytest.raises(ValueError) as err:
    storage.open_store('nosuchscheme://bucket/x')
  assert str(err.value).startswith('cannot open checkpoint_dir '
                                   'nosuchscheme://bucket/x (')
  assert 'file://, s3://, gs://' in str(err.value)
  assert '\n' not in str(err.value)
  # Without pyarrow, a URI says how to get it.
  monkeypatch.setitem(sys.modules, 'pyarrow', None)
  monkeypatch.setitem(sys.modules, 'pyarrow.fs', None)
  with pytest.raises(ValueError, match=r"needs pyarrow: pip install -e "):
    storage.open_store(f'file://{tmp_path}')
  storage.open_store(str(tmp_path))  # A path needs no pyarrow.


def test_the_checkpoint_functions_work_on_a_uri_store(tmp_path):
  pytest.importorskip('pyarrow')
  from tests.test_resume import _job_and_config  # pylint: disable=import-outside-toplevel
  job, config = _job_and_config()
  config = dict(config, checkpoint_dir=f'file://{tmp_path}/ck')
  store = resume.store_of(str(tmp_path / 'wd'), config)
  assert isinstance(store, storage.ArrowStore)
  resume.write(store, job, {
      'format': resume.FORMAT, 'job': job.key,
      'config_digest': resume.config_digest(config, job),
      'code_version': 'abc', 'episodes': 17},
      {'config_digest': resume.config_digest(config, job),
       'episodes_done': 17, 'episodes_budget': 300})
  assert resume.read(store, job, config, 'abc')['episodes'] == 17
  assert resume.summary(store, job.key)['episodes_done'] == 17
  assert resume.kept(store) == (1, 17, 300)
  resume.check(store, [job], config)
  # Its result written: a rerun's clean-up removes it, and a cut write.
  (tmp_path / 'wd' / 'runs').mkdir(parents=True)
  (tmp_path / 'wd' / 'runs' / f'{job.key}.json').write_text('{}')
  store.write('.tmp-cut-x.pt', b'x')
  resume.remove_finished(store, str(tmp_path / 'wd'))
  assert store.names() == []


def test_a_checkpoint_dir_is_one_sweeps_own(tmp_path):
  store = storage.open_store(str(tmp_path / 'ck'))
  config = {'checkpoint_dir': str(tmp_path / 'ck')}
  resume.claim(store, str(tmp_path / 'one'), config)
  resume.claim(store, str(tmp_path / 'one'), config)  # Its own: fine.
  with pytest.raises(ValueError) as err:
    resume.claim(store, str(tmp_path / 'two'), config)
  assert str(err.value) == (
      f'checkpoint_dir {tmp_path}/ck holds the checkpoints of the workdir '
      f'{tmp_path}/one, not {tmp_path}/two; give each sweep a '
      'checkpoint_dir of its own.')
  # The default, inside the workdir, moves with it: no mark.
  default = resume.store_of(str(tmp_path / 'three'), {})
  resume.claim(default, str(tmp_path / 'three'), {})
  assert default.names() == []
  assert default.location == str(tmp_path / 'three' / 'resume')
