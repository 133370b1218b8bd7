"""system_automation_node: input monitoring and the auto-flight mode logic as a lockstep node
(monitor.py, modes.py; per-step logic in step.py, shared with the headless loop; inputs,
outputs and rate in autoflight_common.registry).

Lockstep trigger: /plant/odom, /plant/imu, /plant/air_data, and (optional: a dead or silent
publisher shows as stale data, never as a stalled graph) /traj_gen/trajectory and
/traj_ctrl/u_ol_nrm_K of the same stamp k
-> /autoflight/mode_cmd stamped k+1 (the mode and targets the consumers apply at k+1),
   /autoflight/mode (std_msgs/String, JSON ``{t_s, mode, previous, reason}``, every transition
   and every rejected request, reliable, transient local, depth 100),
   /diagnostics (diagnostic_msgs/DiagnosticArray: one status per monitored signal, on change
   and once per simulated second).
Operator requests: std_msgs/String on /autoflight/mode_request, a JSON (or YAML) mapping
``{mode, heading_deg, alt_m, airspeed_kt}``, applied at the next step (the registry's
``Request`` of the node: ``SystemAutomationStep.mode_request``).
"""
from autoflight_common.codec import decode_stamp
from autoflight_common.registry import NODES, START_SUBSCRIPTIONS, TOPICS
from autoflight_common.ros import messages, qos
from autoflight_common.ros.node_base import StepNode, main_of

MODE_TOPIC = TOPICS['mode'].name
MODE_REQUEST_TOPIC = TOPICS['mode_request'].name
#: every transition must reach the log and late joiners
MODE_QOS = qos.MODE


class SystemAutomationNode(StepNode):
    SPEC = NODES['system_automation_node']

    def __init__(self, **kwargs):
        self._initial = None                # the first stamp's mode command
        super().__init__(**kwargs)     # (the operator requests: the registry's Request)
        # the first stamp's mode command goes out as soon as the plant's first state does
        # (the registry's START_SUBSCRIPTIONS of this node: the real-time plant counts it)
        key, = START_SUBSCRIPTIONS[self.SPEC.name]
        self._first_sub = self.create_subscription(messages.topic_type(key), TOPICS[key].name,
                                                   self._on_first_odom, qos.STREAM, raw=True)

    def _on_first_odom(self, msg):
        if not self.core.started:
            self._send_initial(decode_stamp(msg))

    def _send_initial(self, stamp_ns):
        (_, self._initial), = self.core.initial_msgs(stamp_ns)
        self.pubs['mode_cmd'].publish(self._initial)

    def on_step(self, stamp_ns, m):
        if self._first_sub is not None:
            # the first stamp's command is re-sent with this step's outputs while the plant
            # re-sends the first state (a late subscriber, e.g. the recorder, gets it too)
            if self._initial is None:       # the step's trigger came before _on_first_odom
                self._send_initial(stamp_ns)
            self.repeat_with_step(self.pubs['mode_cmd'], self._initial)
        super().on_step(stamp_ns, m)
        if self._first_sub is not None:     # (not from its own callback)
            self.destroy_subscription(self._first_sub)
            self._first_sub = None


main = main_of(SystemAutomationNode)

if __name__ == '__main__':
    raise SystemExit(main())
