"""gcs_link_node: the MAVLink 2 ground-station link (core in link.py, per-input logic in
step.py; inputs and outputs in autoflight_common.registry) as an observer outside the lockstep
(``node_base.ObserverNode``: the graph never waits for it).

Observes /plant/odom (telemetry on its stamps), /plant/air_data, /plant/fix, /plant/wind,
/traj_gen/trajectory, /autothrust/cmd, /autoflight/mode_cmd, /autoflight/mode (STATUSTEXT),
/traj_gen/status and /traj_gen/plan_ack; publishes the ground station's requests on
/autoflight/mode_request and /traj_gen/plan_request.  docs/ground_station.md.
"""
from autoflight_common.registry import NODES
from autoflight_common.ros.node_base import ObserverNode, main_of


class GcsLinkNode(ObserverNode):
    SPEC = NODES['gcs_link_node']


main = main_of(GcsLinkNode)

if __name__ == '__main__':
    raise SystemExit(main())
