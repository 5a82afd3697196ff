"""Root test configuration: generic settings every test process needs.

Set at import time, before any test module can import rclpy or start a subprocess:

* ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: DDS discovery stays on loopback (always forced).
* ROS_DOMAIN_ID: a per-session default when the caller (e.g. .ci/test) set none, so parallel
  sessions on one machine do not see each other. test/ros/conftest.py gives each ROS test its
  own domain on top of this.
* MPLBACKEND=Agg: plots render without a display.
"""

import logging
import os

import pytest

# Domain IDs 0..101 keep every DDS port below the Linux ephemeral range (ROS 2 docs, "The ROS
# DOMAIN ID"); 1..100 leaves 0 (the everyday default) out.
SESSION_DOMAIN_ID = 1 + os.getpid() % 100

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(SESSION_DOMAIN_ID))
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture(autouse=True)
def _logging_enabled_after_each_test():
    """Undo a test's ``logging.disable(...)``: it is process-wide and would hide the log
    records that later tests (e.g. the once-per-file .tir warnings) assert on."""
    yield
    logging.disable(logging.NOTSET)
