"""traj_gen_node: the waypoint trajectory generation as a lockstep node (core in generator.py
and the modules it composes, per-step logic in step.py, shared with the headless loop; inputs,
outputs and rate in autoflight_common.registry).

Lockstep trigger: /plant/odom and /plant/air_data (TAS and the wind estimate for planning)
and, with ``modes: true`` (default), the mode command /autoflight/mode_cmd (optional: the last
one is kept when system automation is silent) of the same stamp -> /traj_gen/trajectory (the
controller interface of Sect. 2.1; ``active`` 0 while the mode suspends it).
The planned path is published latched on /traj_gen/path whenever planning adds to it, and the
planned radii, segment and warnings on /traj_gen/status (diagnostic_msgs).
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of



class TrajGenNode(StepNode):
    SPEC = NODES['traj_gen_node']

    @property
    def plan(self):
        return self.core.plan


main = main_of(TrajGenNode)

if __name__ == '__main__':
    raise SystemExit(main())
