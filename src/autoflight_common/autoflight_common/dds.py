"""The Fast DDS participant profile of autoflight's processes (no ROS import here).

Fast DDS matches a participant that starts after another one when the older one next
announces itself: every 3 s by default, so a graph of node processes waited ~3 s (and up to
~4 s) for its endpoints at every start.  ``data/fastdds_discovery.xml`` sets that period to
0.25 s and nothing else.  :func:`configure` points Fast DDS at it through the environment
(read when a process creates its first participant, i.e. before its first ``rclpy.init``):
``autoflight_common.ros`` calls it on import (every node module, the runner, the recorder),
and the node processes the runner starts inherit it.  A profile file the user set
(FASTRTPS_DEFAULT_PROFILES_FILE or FASTDDS_DEFAULT_PROFILES_FILE) is left as it is.
"""
import os

#: the environment variables Fast DDS 2.x (Jazzy) and 3.x read for the default profiles file
PROFILE_ENV = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
PROFILE_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'data',
                            'fastdds_discovery.xml')


def configure(env=None):
    """Set the profile in ``env`` (default ``os.environ``) unless one is set; returns the
    file in use (None where the user's own is)."""
    env = os.environ if env is None else env
    if any(env.get(k) for k in PROFILE_ENV):
        return None
    for k in PROFILE_ENV:
        env[k] = PROFILE_FILE
    return PROFILE_FILE
