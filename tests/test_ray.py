"""Nothing lost on Ray: a job whose worker dies mid-job is retried by Ray
and resumes from its checkpoint, on a cluster started apart (its workers in
another folder), and the sweep finishes by itself with the numbers of an
uninterrupted local one. The store's own checks, and what Ray's probe of a
store refuses."""

import os
import subprocess

import pytest

from benchmarks import ray_kill
from launch.sweep import resume
from launch.sweep import storage

pytestmark = pytest.mark.xdist_group('ray')


def test_a_killed_ray_worker_resumes_from_its_checkpoint(tmp_path):
  pytest.importorskip('ray')
  pytest.importorskip('pyarrow')
  apart = tmp_path / 'apart'
  apart.mkdir()
  port = 6393
  started = ray_kill.start_cluster(port, str(apart))
  assert started.returncode == 0, started.stderr[-2000:]
  uri = f'file://{tmp_path}/checkpoints'
  store = storage.open_store(uri)
  workdir = tmp_path / 'on_ray'
  try:
    driver = subprocess.Popen(
        ray_kill.command(str(workdir), port, 2, 60,
                         f'--config.checkpoint_dir={uri}',
                         '--config.checkpoint_seconds=0.5'),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=ray_kill.driver_env(), cwd=str(apart))
    try:
      held = ray_kill.kill_worker_at(store, driver, 30, timeout=240)
      out, err = driver.communicate(timeout=300)
    finally:
      if driver.poll() is None:
        driver.kill()
  finally:
    ray_kill.stop_cluster()
  # Finished by itself, no rerun.
  assert driver.returncode == 0, err[-3000:]
  assert 'sweep done' in out
  # Resumed from the checkpoint that was in the store when its worker died:
  # a restart would give the same numbers, but would say 0 here.
  assert 0 < held < 120
  assert list(ray_kill.resumed_from(str(workdir)).values()) == [held]
  # The result holds it all: the store keeps only its owner's mark.
  assert store.names() == [resume.OWNER]
  local = tmp_path / 'local'
  done = subprocess.run(ray_kill.command(str(local), None, 2, 60),
                        capture_output=True, text=True, check=False,
                        env=ray_kill.driver_env(), cwd=str(apart))
  assert done.returncode == 0, done.stderr[-3000:]
  assert ray_kill.numbers(str(workdir)) == ray_kill.numbers(str(local))
  assert ray_kill.numbers(str(local))


class _DriverOnly(storage.Directory):
  """A store whose files only the driver's process sees (as a local path
  on a machine the remote nodes do not mount): a Ray task finds nothing."""

  def __init__(self, path):
    super().__init__(path)
    self.driver = os.getpid()

  def exists(self, name):
    return os.getpid() == self.driver and super().exists(name)


def test_a_store_a_ray_node_cannot_see_is_refused_before_any_job(tmp_path):
  ray = pytest.importorskip('ray')
  from launch.sweep import ray_executor  # pylint: disable=import-outside-toplevel
  ray.init(address='local', num_cpus=1, include_dashboard=False,
           log_to_driver=False)
  try:
    ray_executor.check_store_on_ray(storage.Directory(str(tmp_path / 'seen')))
    with pytest.raises(ValueError) as err:
      ray_executor.check_store_on_ray(_DriverOnly(str(tmp_path / 'unseen')))
  finally:
    ray.shutdown()
  message = str(err.value)
  assert message.startswith(f'checkpoint_dir {tmp_path}/unseen is not '
                            'reachable from the Ray node ')
  assert '\n' not in message and '--config.checkpoint_seconds=0' in message
  # The probe leaves nothing behind.
  assert not os.listdir(tmp_path / 'seen') and not os.listdir(
      tmp_path / 'unseen')
