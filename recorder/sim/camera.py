# Temporary re-export (issue 19): removed when the importers are updated.
"""The simulated Matrix 3000 moved: the protocol simulator to
``devices.sim.matrix3000``, its film physics to ``recorder.sim.camera_back``
and ``recorder.sim.physics``. ``Matrix3000Simulator`` here is the simulator
with its film physics (``store=``, ``roll``), as it was."""

from devices.sim.matrix3000 import CameraFaults, SimClock
from recorder.sim.camera_back import SimulatedRecorder as Matrix3000Simulator
from recorder.sim.physics import flat_patch_densities

__all__ = ["CameraFaults", "Matrix3000Simulator", "SimClock", "flat_patch_densities"]
