"""The ack gate: what a lockstep supervisor asks before it acknowledges a stamp.

The supervisor (``graph.Supervisor``) acknowledges every complete sample on the ack topic; the
lockstep plant steps on when it has the ack.  A gate registered with
``Supervisor.add_gate(gate)`` can hold that ack back: the supervisor acknowledges a stamp only
once every gate, asked in the order they were added, is :meth:`AckGate.ready` for it (and
stops asking at the first that is not).  A withheld ack is retried by
``Supervisor.retry_ack()``: the supervisor hands that callable to each gate once, at
registration (:meth:`AckGate.bind`), for a gate that knows when it may have opened (the
recorder: after each message it wrote); the runner's loop retries it too.  ROS-free.

The gates of a run: the bag recorder in the runner's process (``recorder_node.StampGate``,
``RecorderNode.gate``: every stamp the supervisor saw is in the bag) and the fault injection's
(``graph``: a kill or restart happens at its stamp exactly).
"""
from typing import Callable, Protocol, Sequence, runtime_checkable


@runtime_checkable
class AckGate(Protocol):
    """An ack gate of a lockstep supervisor (see the module)."""

    def ready(self, stamp_ns: int, topics: Sequence[str]) -> bool:
        """May stamp ``stamp_ns`` be acknowledged?  ``topics``: the full names of the topics
        the supervisor received it on (a re-sent, older stamp is asked again)."""
        ...

    def bind(self, retry: Callable[[], None]) -> None:
        """Called once, by ``Supervisor.add_gate``: ``retry()`` publishes a withheld ack if the
        gates now let it through.  (A gate whose state changes only between the runner's
        retries needs nothing: this default keeps nothing.)"""
        return None
