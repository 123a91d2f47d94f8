"""The Meca500 protocol twin: the simulated arm behind the real TCP protocol.

- :class:`TwinServer`: control port (+ monitoring port for firmware 8.4.x), the
  Connect handshake, status pushes, checkpoints, the cyclic real-time stream;
- :class:`TwinArm`: the controller state machine (queue, pause/clear, errors);
- :class:`MjpegServer`: the endoscope frames as an MJPEG HTTP stream;
- :class:`TwinConfig`: the ``servonet-twin`` schema;
- :func:`open_twin`: all of it on the simulated rig, in real time (a :class:`Twin`).
"""

from servonet.twin.arm import ArmDefaults, TwinArm
from servonet.twin.config import TwinConfig
from servonet.twin.mjpeg import MjpegServer
from servonet.twin.runner import Twin, open_twin
from servonet.twin.server import TwinServer

__all__ = ["open_twin", "Twin", "TwinServer", "TwinArm", "ArmDefaults", "MjpegServer", "TwinConfig"]
