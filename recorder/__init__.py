"""Film-recorder shoot jobs: :func:`shoot` renders scenes and photographs
them onto film, one slide per frame, on the simulated recorder or a real
one (docs/shoot.md); the exposure sequence (``recorder.exposure``), its
journal (``recorder.journal``), films and the simulated film.

Importing the package is light: the work's imports come with the call.
"""

from recorder.job import shoot

__all__ = ["shoot"]
