"""The one registry of the graph (ROS-free): its topics, its nodes and the controller variants.

Every node module, the headless loop (``autoflight_bringup.headless``), the graph runner
(``autoflight_bringup.graph``) and the experiments (``fly_experiment``, ``step_experiment``)
read the names, types, QoS and lockstep wiring from here; ``docs/interfaces.md`` is its table.

A lockstep node is declared by a :class:`NodeSpec`: its step class (``<pkg>/step.py``, ROS-free:
``step.on_msgs(stamp_ns, msgs) -> [(output, value)]`` does the per-step work from the inputs'
serialized messages to the outputs'), its trigger inputs, its outputs, and whether it is an
outer loop (``outer_rate_hz``).  The ROS layer (``autoflight_common.ros.node_base``) and the
headless loop are two carriers of the same declarations.
"""
import importlib
from dataclasses import dataclass, replace

from .modes import uses_modes


@dataclass(frozen=True)
class Topic:
    name: str                   # the topic name, relative to the graph's namespace
    type: str                   # the standard message type, 'pkg/msg/Type'
    qos: str = 'stream'         # a profile of autoflight_common.ros.qos: stream, latched, mode, clock
    stamped: bool = True        # a lockstep topic (serialized, one message per stamp)


#: key -> Topic of every topic the graph's nodes exchange (docs/interfaces.md).  The names are
#: relative: a graph started under a namespace (``autoflight fly --namespace uav1``, or
#: ``--ros-args -r __ns:=/uav1`` by hand) has them under it (``/uav1/plant/odom``); ``clock`` is
#: ``/clock`` without one, and the runner remaps the nodes' ``/clock`` into the namespace
#: (the simulated clock of one aircraft is not another's)
TOPICS = {
    # the plant (plant_sim_node): its state of stamp t_k
    'odom': Topic('plant/odom', 'nav_msgs/msg/Odometry'),
    'imu': Topic('plant/imu', 'sensor_msgs/msg/Imu'),
    'air': Topic('plant/air_data', 'sensor_msgs/msg/JointState'),
    'act': Topic('plant/actuators', 'sensor_msgs/msg/JointState'),
    'fix': Topic('plant/fix', 'sensor_msgs/msg/NavSatFix', stamped=False),
    'wind': Topic('plant/wind', 'geometry_msgs/msg/Vector3Stamped', stamped=False),
    'timing': Topic('plant/timing', 'diagnostic_msgs/msg/DiagnosticArray', 'latched', False),
    'clock': Topic('clock', 'rosgraph_msgs/msg/Clock', 'clock', False),
    # the sensors (sensors_node, `--sensors nominal|degraded`): what the aircraft's sensors
    # measure of the plant's truth, at their rates (the GNSS at sensors_node.gnss_rate_hz)
    'sens_imu': Topic('sensors/imu', 'sensor_msgs/msg/Imu'),
    'sens_gnss_fix': Topic('sensors/gnss/fix', 'sensor_msgs/msg/NavSatFix'),
    'sens_gnss_vel': Topic('sensors/gnss/vel', 'geometry_msgs/msg/TwistWithCovarianceStamped'),
    'sens_baro': Topic('sensors/static_pressure', 'sensor_msgs/msg/FluidPressure'),
    'sens_pitot': Topic('sensors/impact_pressure', 'sensor_msgs/msg/FluidPressure'),
    'sens_oat': Topic('sensors/temperature', 'sensor_msgs/msg/Temperature'),
    'sens_mag': Topic('sensors/mag', 'sensor_msgs/msg/MagneticField'),
    # the navigation solution (navigation_node): the state the controllers consume with
    # `state_source: navigation`, in the forms of the plant's state topics
    'nav_odom': Topic('nav/odom', 'nav_msgs/msg/Odometry'),
    'nav_imu': Topic('nav/imu', 'sensor_msgs/msg/Imu'),
    'nav_air': Topic('nav/air_data', 'sensor_msgs/msg/JointState'),
    'nav_wind': Topic('nav/wind', 'geometry_msgs/msg/TwistWithCovarianceStamped'),
    'nav_health': Topic('nav/health', 'sensor_msgs/msg/JointState'),
    # the chain
    'traj': Topic('traj_gen/trajectory', 'sensor_msgs/msg/JointState'),
    # the takeoff and landing module (takeoff_landing_node): its trajectory in the form of
    # traj_gen's (with its phase) and its ground command (actuator channels, NaN: not overridden)
    'tl_traj': Topic('takeoff_landing/trajectory', 'sensor_msgs/msg/JointState'),
    'tl_cmd': Topic('takeoff_landing/ground_cmd', 'sensor_msgs/msg/JointState'),
    'path': Topic('traj_gen/path', 'nav_msgs/msg/Path', 'latched', False),
    'status': Topic('traj_gen/status', 'diagnostic_msgs/msg/DiagnosticArray', 'latched', False),
    'u': Topic('traj_ctrl/u_ol_nrm_K', 'geometry_msgs/msg/Vector3Stamped'),
    'u_ap': Topic('autopilot/u_ol_nrm_K', 'geometry_msgs/msg/Vector3Stamped'),
    'gamma_limits': Topic('autopilot/gamma_limits', 'geometry_msgs/msg/Vector3Stamped'),
    'thr': Topic('autothrust/cmd', 'sensor_msgs/msg/JointState'),
    'il_cmd': Topic('inner_loop/cmd', 'sensor_msgs/msg/JointState'),
    'actuator_cmd': Topic('actuator_cmd', 'sensor_msgs/msg/JointState'),
    # system automation
    'mode_cmd': Topic('autoflight/mode_cmd', 'sensor_msgs/msg/JointState'),
    'mode': Topic('autoflight/mode', 'std_msgs/msg/String', 'mode', False),
    'mode_request': Topic('autoflight/mode_request', 'std_msgs/msg/String', 'stream', False),
    # route replacement in flight (the ground-station link's missions): JSON {id, plan} in,
    # JSON {id, accepted, reasons, warnings, t_s} out
    'plan_request': Topic('traj_gen/plan_request', 'std_msgs/msg/String', 'stream', False),
    'plan_ack': Topic('traj_gen/plan_ack', 'std_msgs/msg/String', 'stream', False),
    # the runner (`autoflight fly|step`): its supervisor's ack of each complete stamp, the run
    'ack': Topic('autoflight/ack', 'std_msgs/msg/Header', 'stream', False),
    'run_info': Topic('autoflight/run_info', 'std_msgs/msg/String', 'latched', False),
    'diagnostics': Topic('diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', 'stream', False),
}


def topic(key):
    """The (relative) topic name of a registry key."""
    return TOPICS[key].name


def namespace_of(ns):
    """'/uav1' of 'uav1', '/uav1/', '/uav1'; '' of None, '' or '/' (the root namespace)."""
    ns = (ns or '').strip().strip('/')
    return '/' + ns if ns else ''


def full_name(name, ns=None):
    """The fully qualified name of a relative topic name under the namespace ``ns``."""
    return name if name.startswith('/') else f'{namespace_of(ns)}/{name}'


@dataclass(frozen=True)
class Input:
    key: str                    # the name the step's msgs dict uses
    topic: str                  # a TOPICS key
    optional: object = False    # True, or 'modes': optional when the node flies the modes
    modes: bool = False         # only with the auto-flight modes (parameter modes: true)
    outer: bool = False         # published by an outer loop: on the outer grid only, held between
    #: True: part of the aircraft state (the plant's truth 'odom', 'imu', 'air'): read from the
    #: navigation solution ('nav_odom', 'nav_imu', 'nav_air') when the node's parameter
    #: ``state_source`` is 'navigation'
    state: bool = False
    #: a lower-rate input (e.g. the GNSS): the name of the consumer's parameter with its rate
    #: [Hz]; expected on the stamps of that grid only
    rate: str = None
    #: only when the node reads the navigation solution (``state_source: navigation``), e.g.
    #: system automation's monitoring of the navigation's health
    navigation: bool = False
    #: only when takeoff_landing_node runs (the node's parameter ``takeoff_landing``)
    takeoff_landing: bool = False


@dataclass(frozen=True)
class Output:
    key: str                    # the name the step's outputs use
    topic: str                  # a TOPICS key
    modes: bool = False         # only with the auto-flight modes
    next_stamp: bool = False    # stamped for the next (outer) stamp: its consumers apply it then


@dataclass(frozen=True)
class Request:
    """A non-stamped request topic (std_msgs/String) a node takes between its steps: the
    step's ``method(text)`` queues it (applied at the step's next stamp, so the lockstep stays
    deterministic) and returns the outputs to publish at once (``[(output, value)]``)."""
    topic: str                  # a TOPICS key
    method: str                 # the step's method


@dataclass(frozen=True)
class NodeSpec:
    name: str
    module: str                 # the node module (``python -m``)
    cls: str                    # its node class
    step: str                   # 'module:Class' of the ROS-free step
    inputs: tuple
    outputs: tuple
    outer: bool = False         # an outer loop: computes on the outer_rate_hz grid only
    requests: tuple = ()        # Request topics taken between steps
    #: False: not in the lockstep (an observer, e.g. the ground-station link: its ``inputs``
    #: are the topics it watches, never waited for; its ``outputs`` requests it injects)
    lockstep: bool = True

    def step_class(self):
        mod, cls = self.step.split(':')
        return getattr(importlib.import_module(mod), cls)

    def schema(self):
        """The node's declared parameters (``autoflight_common.schema.Schema``): ``SCHEMA`` of
        its step's module (ROS-free)."""
        return importlib.import_module(self.step.split(':')[0]).SCHEMA

    def _modes(self, params):
        """The node flies the auto-flight modes (its parameter ``modes``), where its wiring
        depends on them."""
        if not any(x.modes or getattr(x, 'optional', False) == 'modes'
                   for x in self.inputs + self.outputs):
            return False
        return uses_modes(params)

    def triggers(self, params):
        """The inputs of this node under its parameters: ({key: Input}, optional keys)."""
        modes = self._modes(params)
        nav = params.get('state_source', 'plant') == 'navigation'
        tl = params.get('takeoff_landing', False) is True
        ins = {i.key: (replace(i, topic=NAV_STATE[i.topic]) if nav and i.state else i)
               for i in self.inputs if (modes or not i.modes) and (nav or not i.navigation)
               and (tl or not i.takeoff_landing)}
        optional = tuple(k for k, i in ins.items()
                         if i.optional is True or (i.optional == 'modes' and modes))
        return ins, optional

    def outputs_for(self, params):
        modes = self._modes(params)
        return {o.key: o for o in self.outputs if modes or not o.modes}


#: the plant's truth topic -> the navigation solution's topic of the same form
NAV_STATE = {'odom': 'nav_odom', 'imu': 'nav_imu', 'air': 'nav_air'}

_PLANT_STATE = (Input('odom', 'odom', state=True), Input('imu', 'imu', state=True),
                Input('air', 'air', state=True))

#: every node of the graph, in the lockstep order of one stamp (the headless loop runs them so)
NODES = {
    'plant_sim_node': NodeSpec(
        'plant_sim_node', 'plant_sim_node.node', 'PlantSimNode', 'plant_sim_node.step:PlantSimStep',
        inputs=(Input('cmd', 'actuator_cmd'),),
        outputs=(Output('odom', 'odom'), Output('imu', 'imu'), Output('air', 'air'),
                 Output('act', 'act'))),
    # the sensors and the navigation (`--sensors nominal|degraded`; docs/sensors.md,
    # docs/navigation.md): the truth -> measurements -> the navigation solution
    'sensors_node': NodeSpec(
        'sensors_node', 'sensors_node.node', 'SensorsNode', 'sensors_node.step:SensorsStep',
        inputs=(Input('odom', 'odom'), Input('imu', 'imu'), Input('air', 'air')),
        outputs=(Output('imu', 'sens_imu'), Output('gnss_fix', 'sens_gnss_fix'),
                 Output('gnss_vel', 'sens_gnss_vel'), Output('baro', 'sens_baro'),
                 Output('pitot', 'sens_pitot'), Output('oat', 'sens_oat'),
                 Output('mag', 'sens_mag'))),
    'navigation_node': NodeSpec(
        'navigation_node', 'navigation_node.node', 'NavigationNode',
        'navigation_node.step:NavigationStep',
        inputs=(Input('imu', 'sens_imu'),
                Input('gnss_fix', 'sens_gnss_fix', rate='gnss_rate_hz'),
                Input('gnss_vel', 'sens_gnss_vel', rate='gnss_rate_hz'),
                Input('baro', 'sens_baro'), Input('pitot', 'sens_pitot'),
                Input('oat', 'sens_oat'), Input('mag', 'sens_mag')),
        outputs=(Output('odom', 'nav_odom'), Output('imu', 'nav_imu'), Output('air', 'nav_air'),
                 Output('wind', 'nav_wind'), Output('health', 'nav_health'))),
    'autopilot_node': NodeSpec(
        'autopilot_node', 'autopilot_node.node', 'AutopilotNode', 'autopilot_node.step:AutopilotStep',
        inputs=_PLANT_STATE + (Input('act', 'act'),
                               Input('mode', 'mode_cmd', optional=True, modes=True)),
        outputs=(Output('thr', 'thr'), Output('u_ap', 'u_ap', modes=True),
                 Output('gamma_limits', 'gamma_limits', modes=True, next_stamp=True)),
        outer=True),
    'traj_gen_node': NodeSpec(
        'traj_gen_node', 'traj_gen_node.node', 'TrajGenNode', 'traj_gen_node.step:TrajGenStep',
        inputs=(Input('odom', 'odom', state=True), Input('air', 'air', state=True),
                Input('mode', 'mode_cmd', optional=True, modes=True)),
        outputs=(Output('traj', 'traj'), Output('path', 'path'), Output('status', 'status'),
                 Output('plan_ack', 'plan_ack')),
        outer=True, requests=(Request('plan_request', 'plan_request'),)),
    # the automatic takeoff and landing module (a plan with takeoff: or landing:): the second
    # trajectory source of the same trajectory controller (paper Fig. 1), and the ground-roll
    # law's command over the inner loop's on the runway (docs/takeoff_landing.md)
    'takeoff_landing_node': NodeSpec(
        'takeoff_landing_node', 'takeoff_landing_node.node', 'TakeoffLandingNode',
        'takeoff_landing_node.step:TakeoffLandingStep',
        inputs=_PLANT_STATE + (Input('act', 'act'),
                               Input('mode', 'mode_cmd', optional=True, modes=True)),
        outputs=(Output('traj', 'tl_traj'), Output('ground_cmd', 'tl_cmd')), outer=True),
    'traj_ctrl_node': NodeSpec(
        'traj_ctrl_node', 'traj_ctrl_node.node', 'TrajCtrlNode', 'traj_ctrl_node.step:TrajCtrlStep',
        inputs=_PLANT_STATE + (Input('traj', 'traj'),
                               Input('gl', 'gamma_limits', optional=True, modes=True),
                               Input('tl', 'tl_traj', takeoff_landing=True)),
        outputs=(Output('u', 'u'),), outer=True),
    'cmd_transform_node': NodeSpec(
        'cmd_transform_node', 'cmd_transform_node.node', 'CmdTransformNode',
        'cmd_transform_node.step:CmdTransformStep',
        inputs=(Input('odom', 'odom', state=True), Input('u', 'u', optional='modes'),
                Input('mode', 'mode_cmd', optional=True, modes=True),
                Input('u_ap', 'u_ap', modes=True)),
        outputs=(Output('il_cmd', 'il_cmd'),), outer=True),
    'step_command_node': NodeSpec(
        'step_command_node', 'autoflight_bringup.step_command_node', 'StepCommandNode',
        'autoflight_bringup.step_command:StepCommandStep',
        inputs=(Input('odom', 'odom', state=True), Input('imu', 'imu', state=True)),
        outputs=(Output('il_cmd', 'il_cmd'),), outer=True),
    'system_automation_node': NodeSpec(
        'system_automation_node', 'system_automation_node.node', 'SystemAutomationNode',
        'system_automation_node.step:SystemAutomationStep',
        inputs=_PLANT_STATE + (Input('traj', 'traj', optional=True),
                               Input('u', 'u', optional=True),
                               Input('nav', 'nav_health', optional=True, navigation=True),
                               Input('tl', 'tl_traj', optional=True, takeoff_landing=True)),
        outputs=(Output('mode_cmd', 'mode_cmd', next_stamp=True), Output('mode', 'mode'),
                 Output('diagnostics', 'diagnostics')),
        outer=True, requests=(Request('mode_request', 'mode_request'),)),
    'inner_loop_node': NodeSpec(
        'inner_loop_node', 'inner_loop_node.node', 'InnerLoopNode', 'inner_loop_node.step:InnerLoopStep',
        inputs=_PLANT_STATE + (Input('act', 'act'),
                               Input('cmd', 'il_cmd', optional=True, outer=True),
                               Input('thr', 'thr', optional=True, outer=True),
                               Input('ground', 'tl_cmd', optional=True, outer=True,
                                     takeoff_landing=True)),
        outputs=(Output('cmd', 'actuator_cmd'),)),
    # not in the lockstep: the MAVLink ground-station link (autoflight fly --mavlink) watches
    # the plant, the trajectory and the modes and injects mode and plan requests
    'gcs_link_node': NodeSpec(
        'gcs_link_node', 'gcs_link_node.node', 'GcsLinkNode', 'gcs_link_node.step:GcsLinkStep',
        inputs=(Input('odom', 'odom'), Input('air', 'air'), Input('fix', 'fix'),
                Input('wind', 'wind'), Input('traj', 'traj'), Input('thr', 'thr'),
                Input('mode_cmd', 'mode_cmd'), Input('mode', 'mode'), Input('status', 'status'),
                Input('plan_ack', 'plan_ack')),
        outputs=(Output('mode_request', 'mode_request'), Output('plan_request', 'plan_request')),
        lockstep=False),
}

#: the nodes `--sensors nominal|degraded` adds to a node set (the controllers then take
#: ``state_source: navigation``)
SENSING_NODES = ('sensors_node', 'navigation_node')
#: the node a plan with a takeoff or a landing adds (its consumers then take
#: ``takeoff_landing: true``)
TAKEOFF_LANDING_NODES = ('takeoff_landing_node',)

#: the node sets `autoflight fly` and `autoflight step` run
FLY_NODES = ('plant_sim_node', 'autopilot_node', 'traj_gen_node', 'traj_ctrl_node',
             'cmd_transform_node', 'inner_loop_node', 'system_automation_node')
STEP_NODES = ('plant_sim_node', 'autopilot_node', 'inner_loop_node', 'step_command_node')

#: the trajectory controller's variants (traj_ctrl_node parameter ``variant``; --controller)
CONTROLLER_VARIANTS = ('ndi', 'pd', 'ndi_i', 'l1', 'npfg')


#: the nodes whose outputs are the aircraft state of a stamp (truth, measurements, estimate):
#: in real time (``clock: realtime``) their messages are joined by stamp, the others' taken newest
STATE_CHAIN = ('plant_sim_node', 'sensors_node', 'navigation_node')


def input_period_ns(spec, inp, params):
    """The period [ns] of a lower-rate input ``inp`` of the node ``spec`` (``Input.rate``: its
    rate is the node's parameter of that name, its schema's default where not given), or None
    for an input of every stamp."""
    if not inp.rate:
        return None
    from .lockstep import period_ns
    rate = params.get(inp.rate)
    return period_ns(spec.schema().default(inp.rate) if rate is None else rate, inp.rate)


#: subscriptions a node holds from its start to its first step, besides its inputs (system
#: automation takes the first state to send its initial mode command)
START_SUBSCRIPTIONS = {'system_automation_node': ('odom',)}


def subscriptions(topic, node_params):
    """How many subscriptions of the topic ``topic`` (a TOPICS key) the nodes of
    ``node_params`` ({node name: its parameters}) hold at their start (the real-time plant
    waits for all of them: ``min_state_subscribers``)."""
    n = 0
    for name, params in node_params.items():
        ins, _ = NODES[name].triggers(params)
        n += sum(1 for i in ins.values() if i.topic == topic)
        n += START_SUBSCRIPTIONS.get(name, ()).count(topic)
    return n


def lockstep_order(node_names):
    """The lockstep nodes of a set in the order of one lockstep stamp (the registry's order;
    nodes outside the lockstep, e.g. gcs_link_node, are left out)."""
    unknown = sorted(set(node_names) - set(NODES))
    if unknown:
        raise ValueError(f'unknown node(s) {unknown} (known: {", ".join(NODES)})')
    return [n for n in NODES if n in set(node_names) and NODES[n].lockstep]


def log_topics(keys):
    """{key: topic name} of registry keys (an experiment's logged topics)."""
    return {k: TOPICS[k].name for k in keys}
