"""colour-science, imported quietly: it warns that its plotting needs
matplotlib, which portray does not use."""

from __future__ import annotations

import warnings
from typing import Any


def colour() -> Any:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message='"Matplotlib" related API features')
        import colour as module
    return module
