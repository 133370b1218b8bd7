"""step_command_node: publishes the step experiment's inner-loop command in lockstep
(per-step logic: step_command.StepCommandStep, shared with the headless loop; inputs, outputs
and rate in autoflight_common.registry)."""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import StepNode, main_of


class StepCommandNode(StepNode):
    SPEC = NODES['step_command_node']


main = main_of(StepCommandNode)

if __name__ == '__main__':
    raise SystemExit(main())
