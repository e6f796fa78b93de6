"""Make ``build_survey.csv`` in this folder (deterministic).

Run from the repository root::

    python netlists/data/wells/make_survey.py

``build_survey.csv`` -- a build-and-hold well, as a directional company exports it
    Vertical to a kick-off at 1,000 ft, a build of 3 deg/100 ft at an azimuth of 45 deg
    to 30 deg at 2,000 ft, then held at 30 deg to 5,000 ft MD; a station every 100 ft.
    The columns are MD, Inc, Azi and TVD with their units in the header.  The TVD is the
    circular arc's closed form, not a minimum-curvature sum: ``MD`` down to the kick-off,
    ``1000 + R sin(I)`` over the build (``R = 100 ft / 3 deg``, 1,909.86 ft), and
    ``cos(30 deg)`` per foot held.  (The reader checks the column against its own minimum
    curvature, to 1 ft + 0.2 % of MD.)  It is the hole of ``benchmarks/nonlinear.py
    --deviated`` and of the deviated examples in docs/pump.md: a 4,000 ft pump lies at
    3,686.98 ft TVD on it.
"""

from __future__ import annotations

import math
from pathlib import Path

KICKOFF, RATE, HOLD, AZIMUTH, TD = 1000.0, 3.0, 30.0, 45.0, 5000.0  # ft, deg/100 ft, deg


def station(md: float) -> tuple[float, float]:
    """Inclination [deg] and TVD [ft] at ``md`` [ft], in closed form."""
    radius = 100.0 / math.radians(RATE)
    end = KICKOFF + HOLD / RATE * 100.0  # the build's end, 2,000 ft
    if md <= KICKOFF:
        return 0.0, md
    if md <= end:
        inc = (md - KICKOFF) * RATE / 100.0
        return inc, KICKOFF + radius * math.sin(math.radians(inc))
    top = KICKOFF + radius * math.sin(math.radians(HOLD))
    return HOLD, top + (md - end) * math.cos(math.radians(HOLD))


def main() -> None:
    lines = ["# build-and-hold: vertical to 1000 ft, 3 deg/100 ft at azimuth 45 deg to 30 deg, "
             "held to 5000 ft (netlists/data/wells/make_survey.py)",
             "MD [ft],Inc [deg],Azi [deg],TVD [ft]"]
    for k in range(int(TD / 100.0) + 1):
        md = 100.0 * k
        inc, tvd = station(md)
        lines.append(f"{md:.0f},{inc:.2f},{AZIMUTH if inc else 0.0:.2f},{tvd:.2f}")
    Path(__file__).with_name("build_survey.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
