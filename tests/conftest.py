"""Test setup: headless rendering through EGL (Mesa on a CPU-only machine)."""

import os

os.environ.setdefault('MUJOCO_GL', 'egl')
