"""Shared fixtures of the core tests."""

import pytest


@pytest.fixture(params=["auto", "sdirk2"])
def scheme(request):
    """The default scheme ("auto": "ros2" for every test muscle here) and "sdirk2", which "auto" uses for
    very stiff tendons: tests taking this fixture run under both."""
    return request.param
