"""ROS 2 (rclpy) helpers: only node modules import this sub-package.

Importing it sets autoflight's Fast DDS participant profile for this process and the
processes it starts (``autoflight_common.dds``: fast matching of nodes started one after
another), unless the user set a profile file of their own.
"""
from .. import dds as _dds

_dds.configure()
