"""Time domain: the exact LTI kernel, source waveforms, time responses and energy balance.

The public names are importable from here (loaded on first use, so that importing a
light module of the subpackage does not load sympy and scipy):

>>> from ve_circuits.timedomain import load_series, simulate
>>> simulate.__module__, load_series.__module__
('ve_circuits.timedomain.timeresponse', 've_circuits.timedomain.series')
"""

from __future__ import annotations

import importlib
from typing import Any

from ve_circuits._moved import keep_old_paths

# the banded eigen-solvers moved to numerics/ (docs/architecture.md: moves)
keep_old_paths({"ve_circuits.timedomain.banded": "ve_circuits.numerics.banded"})

#: public name -> the module of this subpackage that defines it
_HOMES = {
    "Response": "timeresponse", "simulate": "timeresponse",
    "periodic_response": "timeresponse", "check_response": "timeresponse",
    "ExactForm": "timeresponse", "exact_form": "timeresponse",
    "load_series": "series", "parse_waveform": "sources", "source_waveform": "sources",
    "initial_state": "initial",
    "simulate_smooth": "netsmooth", "linearised": "linearise",
    "simulate_smooth_energy": "smoothenergy", "periodic_smooth": "smoothperiodic",
    "check_time_grid": "timescales", "mode_rates": "timescales",
    "check_not_flushed": "timescales",
    "engine_for": "engines",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
