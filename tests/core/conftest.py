"""Shared fixtures of the core tests."""

import pytest


@pytest.fixture(params=["auto", "ros2_resolved", "sdirk2"])
def scheme(request):
    """The default scheme ("auto": "ros2" for every test muscle here), "ros2_resolved" ("auto" for very
    stiff tendons) and "sdirk2": tests taking this fixture run under each."""
    return request.param
