"""A headless GL backend by default, where no display and no MUJOCO_GL is set.

dm_control picks its GL backend from MUJOCO_GL when it is first imported;
unset, it tries GLFW, which on a Linux machine without a display prints a
`GLFWError ... DISPLAY` warning at import (and cannot render). Where neither
MUJOCO_GL nor a display is set, this picks EGL, or OSMesa, whichever
library is installed. A user's MUJOCO_GL always wins, and so does a display.
"""

import ctypes.util
import os
import sys

# Headless backends in order of preference, with the library each loads.
_HEADLESS = (('egl', 'EGL'), ('osmesa', 'OSMesa'))


def default_backend(environ, platform=sys.platform,
                    find=ctypes.util.find_library):
  """The MUJOCO_GL to set for `environ`, or None to leave it to dm_control.

  Args:
    environ: the process's environment (a mapping).
    platform: `sys.platform`; only Linux needs a headless pick (macOS and
      Windows render without an X display).
    find: looks up a shared library by name (`ctypes.util.find_library`).
  """
  if (not platform.startswith('linux') or environ.get('MUJOCO_GL')
      or environ.get('DISPLAY') or environ.get('WAYLAND_DISPLAY')):
    return None
  return next((backend for backend, lib in _HEADLESS if find(lib)), None)


def set_default_backend():
  """Sets MUJOCO_GL for this process where `default_backend` picks one."""
  backend = default_backend(os.environ)
  if backend:
    os.environ['MUJOCO_GL'] = backend


# On import: `hetero_suite/__init__.py` imports this module before anything
# that loads dm_control.
set_default_backend()
