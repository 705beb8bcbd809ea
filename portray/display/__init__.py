"""Display transforms: scene CIE XYZ to what a particular display or film
recorder needs (report sections 2.2-2.3). See ``docs/display.md``."""

from portray.display.pipeline import (
    EQUAL_ENERGY_WHITE,
    DisplayOptions,
    device_codes_to_linear,
    device_codes_to_xyz,
    xyz_to_device_codes,
    xyz_to_device_linear,
)
from portray.display.profile import (
    DeviceProfile,
    ProfileError,
    Transfer,
    load_profile,
    parse_profile,
    read_profile,
    shipped_profiles,
    write_profile,
)
from portray.display.transfer import quantize

__all__ = [
    "EQUAL_ENERGY_WHITE",
    "DeviceProfile",
    "DisplayOptions",
    "ProfileError",
    "Transfer",
    "device_codes_to_linear",
    "device_codes_to_xyz",
    "load_profile",
    "parse_profile",
    "quantize",
    "read_profile",
    "shipped_profiles",
    "write_profile",
    "xyz_to_device_codes",
    "xyz_to_device_linear",
]
