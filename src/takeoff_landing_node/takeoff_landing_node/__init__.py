"""Automatic takeoff and landing (ROS-free core; node module node.py)."""
