"""Display transforms: scene CIE XYZ to what a particular display or film
recorder needs (report sections 2.2-2.3). See ``docs/display.md``."""

from portray.display.gamut import DisplayOptions
from portray.display.pipeline import (
    EQUAL_ENERGY_WHITE,
    device_codes_to_linear,
    device_codes_to_xyz,
    xyz_to_device_codes,
    xyz_to_device_linear,
)
from portray.display.profile import DeviceProfile, ProfileError
from portray.display.profile_file import (
    load_profile,
    parse_profile,
    read_profile,
    shipped_profiles,
    write_profile,
)
from portray.display.shaper_matrix import ShaperMatrixProfile
from portray.display.table import TableProfile
from portray.display.transfer import Transfer, quantize

__all__ = [
    "EQUAL_ENERGY_WHITE",
    "DeviceProfile",
    "DisplayOptions",
    "ProfileError",
    "ShaperMatrixProfile",
    "TableProfile",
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
