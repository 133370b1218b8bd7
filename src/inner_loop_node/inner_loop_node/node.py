"""inner_loop_node: the gain-scheduled inner loop as a lockstep node (core in control.py, per-step
logic in step.py, shared with the headless loop; inputs, outputs and rate in
autoflight_common.registry).

Lockstep trigger: the plant's state (odom, imu, air data, actuator positions until the bumpless
start) and the inner-loop and autothrust commands of the same stamp (optional: held between the
outer loops' stamps and when their publisher dies) -> /actuator_cmd.
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class InnerLoopNode(StepNode):
    SPEC = NODES['inner_loop_node']


main = main_of(InnerLoopNode)

if __name__ == '__main__':
    raise SystemExit(main())
