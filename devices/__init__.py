"""Transports (serial, USB), the drivers of the frame buffers (``fb8``,
``comtal``) and of the film recorder (``matrix3000``), and the interfaces
they implement (``framebuffer``, ``film_recorder``); ``devices.sim`` holds
the simulated hardware. This package imports nothing of ``portray``,
``recorder`` or ``calibration``."""
