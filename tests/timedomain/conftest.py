"""Fixtures of the time-domain tests: which loop of the exact-event engine runs a case."""

from __future__ import annotations

import pytest

from ve_circuits.timedomain import friction


@pytest.fixture(params=["lean", "general", "reduced"])
def friction_loop(request, monkeypatch):
    """Which of :mod:`ve_circuits.timedomain.friction`'s loops runs the case: the small
    systems' lean loop, the general loop, or the large systems' reduced forms (the last
    two forced on a small network by their size thresholds)."""
    if request.param != "lean":
        monkeypatch.setattr(friction, "LEAN_STATES", -1)
    if request.param == "reduced":
        monkeypatch.setattr(friction, "_REDUCED_STATES", 0)
    return request.param
