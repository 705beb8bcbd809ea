"""What a render is asked to do: :class:`RenderSettings`.

The ranges are checked once, in the core (``_core.check_settings``, which
the renderer applies too), and raise :class:`~portray.errors.SettingsError`;
here only the types are checked.

Examples
--------
>>> settings = RenderSettings(width=64, height=48)
>>> settings.bands.count, settings.max_depth
(6, 10)
>>> RenderSettings(max_depth=300)
Traceback (most recent call last):
...
portray.errors.SettingsError: the depth limit must be 0 to 256, not 300
>>> RenderSettings(spp=256, spp_error=0.01).spp
256
>>> RenderSettings(spp_error=0)
Traceback (most recent call last):
...
portray.errors.SettingsError: the adaptive sampling error must be a finite number above 0, not 0.0
>>> RenderSettings(spp=8, light_samples=16).light_samples
16
>>> RenderSettings(spp=256, spp_lab_error=1.0).spp_lab_error
1.0
"""

from __future__ import annotations

import numbers
import operator
from dataclasses import dataclass, field

from portray import _core
from portray.errors import SettingsError
from portray.spectral import BandLayout, SampleLayout

DEFAULT_AA_THRESHOLD = 0.04
"""Refine a pixel when a corner's X, Y or Z differs from the mean by more."""
MAX_AA_DEPTH = _core.MAX_AA_DEPTH
"""The most levels of supersampling refinement (the core's limit: 4**6
sub-pixels a pixel at most)."""
DEFAULT_SPP = 64
"""Rays per pixel for the distributed effects, unless asked otherwise."""
MOST_DEFAULT_TIME_SAMPLES = 64
"""The most time slices a motion-blurred frame is cut into unless asked
otherwise (:attr:`RenderSettings.time_slices`)."""
MAX_TIME_SAMPLES = _core.MAX_TIME_SAMPLES
"""The most time slices a frame takes (the core's limit)."""


@dataclass(frozen=True)
class RenderSettings:
    """What a render is asked to do (report 6.2.2 and the conventions)."""

    width: int = 512
    height: int = 512
    bands: BandLayout | SampleLayout = field(default_factory=SampleLayout.optimised)
    """How spectra are sampled: by default the 6-sample optimised rule; the
    report's eight 50 nm bands are ``BandLayout.equal(8)``."""
    aa_threshold: float | None = DEFAULT_AA_THRESHOLD
    """``None`` turns adaptive supersampling off (one ray per pixel centre)."""
    aa_depth: int = 1
    """Levels of refinement; 1 is the report's 3 x 3 grid."""
    max_depth: int = 10
    depth_threshold: float = 1 / 512
    """Adaptive depth control: secondary rays that could contribute less
    than this to the pixel are not traced."""
    threads: int = 0
    """0: one per core."""
    tile_size: int = 32
    plan: bool = True
    """Apply the render plan's whole-scene decisions (portray.plan): one
    spectral band when every spectrum is flat."""
    region: tuple[int, int, int, int] | None = None
    """Only this part of the image, ``(x, y, width, height)`` in pixels from
    the top left (a distributed render's work unit); every pixel comes out
    exactly as in the whole image."""
    without: tuple[str, ...] = ()
    """Work-saving shortcuts of the core not to take (names in
    ``portray._core.SHORTCUTS``; ``portray render --without``): the work they
    leave out is done after all, so that benchmarks can time each one."""
    spp: int = DEFAULT_SPP
    """Rays per pixel for the distributed effects (a lens's depth of field,
    lights with a size, glossy surfaces; ``portray render --spp``), 1 to
    2**20; the most a pixel takes with ``spp_error``. A scene that uses
    none of them is rendered as before, and this has no effect."""
    spp_error: float | None = None
    """Adaptive sampling (``--spp-error``): each pixel stops once the
    estimated standard error of its luminance, relative to its mean, is
    below this, after at least 16 samples and checked every 16; ``None``:
    every pixel takes ``spp`` rays."""
    time_samples: int | None = None
    """Motion blur (:mod:`portray.motion`): the time slices a frame whose
    scene moves while the shutter is open is cut into, 1 (a sharp frame) to
    ``MAX_TIME_SAMPLES``; ``None``: :attr:`time_slices` chooses. No effect
    on a render of one compiled scene."""

    @property
    def time_slices(self) -> int:
        """The time slices of a blurred frame: ``time_samples``, or the
        samples per pixel up to ``MOST_DEFAULT_TIME_SAMPLES`` (then every
        slice takes a pixel's samples in equal shares, one each at 64 or
        fewer, and each slice costs a compilation and a world).

        Examples
        --------
        >>> RenderSettings().time_slices, RenderSettings(spp=16).time_slices
        (64, 16)
        >>> RenderSettings(spp=1024).time_slices, RenderSettings(time_samples=8).time_slices
        (64, 8)
        """
        if self.time_samples is not None:
            return self.time_samples
        return min(self.spp, MOST_DEFAULT_TIME_SAMPLES)

    spp_lab_error: float | None = None
    """Adaptive sampling by colour: each pixel stops once the estimated
    standard error of its CIELAB colour (against the scene white, which the
    display shows as white; linearised at its mean) is below this many
    ΔE*ab, and its luminance's below ``spp_error`` when that is given too,
    after at least 16 samples and checked every 16, at most ``spp``. It asks
    what the picture shows: less of dark pixels than a relative rule, and
    colour noise too; ``None``: not this rule."""
    light_samples: int = 1
    """Light-sample splitting: the points drawn on each light with a size
    (and their shadow rays) at every surface a ray meets, each worth its
    share of the light, 1 to 256; 1 (the default) is one a ray. More of them
    smooth soft shadows at the cost of shadow rays alone, so that a scene
    whose noise is in its penumbrae takes fewer ``spp``. No effect on a
    scene without such lights."""

    def __post_init__(self) -> None:
        _check_types(self)
        _core.check_settings(self)

    def describe(self) -> str:
        aa = (
            "off"
            if self.aa_threshold is None
            else f"threshold {self.aa_threshold:g}, depth {self.aa_depth}"
        )
        return (
            f"{self.width}x{self.height}, {self.bands.describe()}, anti-aliasing {aa}, "
            f"depth limit {self.max_depth}, depth threshold {self.depth_threshold:g}"
            + (f", without {', '.join(self.without)}" if self.without else "")
        )


_WHOLE = ((numbers.Integral,), "a whole number")
_NUMBER = (numbers.Real,)
_TYPES: dict[str, tuple[tuple[type, ...], str]] = {
    "width": _WHOLE,
    "height": _WHOLE,
    "bands": ((BandLayout, SampleLayout), "a BandLayout or SampleLayout"),
    "aa_threshold": ((*_NUMBER, type(None)), "a number or None"),
    "aa_depth": _WHOLE,
    "max_depth": _WHOLE,
    "depth_threshold": (_NUMBER, "a number"),
    "threads": _WHOLE,
    "tile_size": _WHOLE,
    "plan": ((bool,), "True or False"),
    "region": ((tuple, type(None)), "a tuple (x, y, width, height) or None"),
    "without": ((tuple, list), "a tuple of shortcut names"),
    "spp": _WHOLE,
    "spp_error": ((*_NUMBER, type(None)), "a number or None"),
    "time_samples": ((numbers.Integral, type(None)), "a whole number or None"),
    "spp_lab_error": ((*_NUMBER, type(None)), "a number or None"),
    "light_samples": _WHOLE,
}


def _fits(value: object) -> bool:
    """A whole number of 64 bits, as the core takes them."""
    return isinstance(value, numbers.Integral) and -(2**63) <= operator.index(value) < 2**63


def _check_types(settings: RenderSettings) -> None:
    """A ``TypeError`` naming the first field of the wrong type; the core
    checks the values (it takes whole numbers of 64 bits, so that a larger
    one is refused here: it has no 64-bit value to report)."""
    for name, (types, words) in _TYPES.items():
        value = getattr(settings, name)
        if not isinstance(value, types):
            raise TypeError(f"RenderSettings.{name} must be {words}, not {type(value).__name__}")
        if types is _WHOLE[0] and not _fits(value):
            raise SettingsError(f"RenderSettings.{name} is {value}: beyond 64 bits")
    if settings.time_samples is not None and not _fits(settings.time_samples):
        raise SettingsError(
            f"RenderSettings.time_samples is {settings.time_samples}: beyond 64 bits"
        )
    region = settings.region
    if region is not None and not (len(region) == 4 and all(_fits(v) for v in region)):
        raise TypeError(
            "RenderSettings.region must be four 64-bit whole numbers (x, y, width, height)"
        )
    if not all(isinstance(name, str) for name in settings.without):
        raise TypeError("RenderSettings.without must hold shortcut names (str)")


__all__ = [
    "DEFAULT_AA_THRESHOLD",
    "DEFAULT_SPP",
    "MAX_AA_DEPTH",
    "MAX_TIME_SAMPLES",
    "MOST_DEFAULT_TIME_SAMPLES",
    "RenderSettings",
]
