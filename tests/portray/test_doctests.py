"""The examples in the docstrings run and give what they show: every
module of the four packages, found by walking them (no hand-kept list)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
from typing import Any

import numpy as np
import pytest

PACKAGES = ["portray", "devices", "recorder", "calibration"]


def _modules() -> list[str]:
    names = []
    for package_name in PACKAGES:
        package = importlib.import_module(package_name)
        names.append(package_name)
        for found in pkgutil.walk_packages(package.__path__, f"{package_name}."):
            if not found.name.endswith(".__main__"):
                names.append(found.name)
    return sorted(names)


MODULES = _modules()


def _numpy_printing() -> Any:
    """numpy's default printing, whatever an earlier import left it as
    (colour-science sets a sign column)."""
    return np.printoptions(
        precision=8,
        threshold=1000,
        edgeitems=3,
        linewidth=75,
        suppress=False,
        sign="-",
        floatmode="maxprec",
        legacy=False,
    )


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    # A failing example is printed in full; pytest shows it with the failure.
    with _numpy_printing():
        failures, _ = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert failures == 0


def test_the_packages_have_examples() -> None:
    with _numpy_printing():
        attempted = sum(
            doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)[1]
            for name in MODULES
        )
    # The count today is 35: a module that lost its examples would show here.
    assert attempted >= 30
