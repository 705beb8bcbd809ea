"""The Comtal Vision One/20 on USB bulk endpoints (docs/protocols/comtal.md)."""

from devices.comtal.driver import ComtalDriver
from devices.comtal.protocol import PRODUCT_ID, VENDOR_ID

__all__ = ["PRODUCT_ID", "VENDOR_ID", "ComtalDriver"]
