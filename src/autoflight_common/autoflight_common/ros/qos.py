"""QoS profiles used across the graph (documented in docs/interfaces.md)."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: lockstep data flow: every message matters (reliable, keep last 50)
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)

#: latched data (planned path, mode, configuration): late joiners get the last value
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: /clock as the plant offers it (rclpy's time source subscribes best effort, depth 1)
CLOCK = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                   reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE)

#: the mode transitions: every one must reach the log and late joiners
MODE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                  reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: registry.Topic.qos -> profile
PROFILES = {'stream': STREAM, 'latched': LATCHED, 'clock': CLOCK, 'mode': MODE}
