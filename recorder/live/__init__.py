"""Live sources of the robot: device adapters, clock synchronisation and fault handling.

``docs/recording.md`` describes them. The device adapters (ROS 2 over Zenoh, a Hokuyo
over SCIP 2.0, OpenCV cameras, dialogue on a local socket) plug into the source registry
(:mod:`recorder.sources`); :mod:`recorder.live.session` records several of them at once,
each on its own thread, with its clock synchronised to the recording clock
(:mod:`recorder.live.clocks`) and its faults reported as gap events.
"""

from __future__ import annotations

__all__: list[str] = []
