"""Directional surveys (issue 21, deviated wells): minimum curvature and soft-string side
loads against closed forms worked out here."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ve_circuits.errors import InputFileError
from ve_circuits.wells.survey import Survey, read_survey, side_loads, survey_at


def _build(radius: float, azimuth: float, stations: int, length: float) -> Survey:
    md = np.linspace(0.0, length, stations)
    return Survey(md, md / radius, np.full(stations, azimuth))


def test_minimum_curvature_is_exact_on_a_circular_build():
    """A build from vertical on a circle of radius R: at inclination I the hole is
    R (1 - cos I) out along the azimuth and R sin I down; the dogleg severity is 1/R."""
    R, az = 500.0, math.radians(37.0)
    s = _build(R, az, 41, 700.0)
    north, east, tvd = s.positions
    inc = s.md / R
    assert np.allclose(north, R * (1 - np.cos(inc)) * math.cos(az), rtol=0, atol=1e-9)
    assert np.allclose(east, R * (1 - np.cos(inc)) * math.sin(az), rtol=0, atol=1e-9)
    assert np.allclose(tvd, R * np.sin(inc), rtol=0, atol=1e-9)
    assert np.allclose(s.dls, 1 / R, rtol=1e-12)
    # the dogleg severity in the field's unit, deg per 100 ft
    assert s.dls[0] * 180 / math.pi * 30.48 == pytest.approx(3.49275, rel=1e-5)  # 1/500 rad/m


def test_dogleg_of_a_turn_at_constant_inclination():
    """Turning the azimuth by dA at inclination I: cos beta = cos^2 I + sin^2 I cos dA."""
    inc, d_a = math.radians(60.0), math.radians(20.0)
    s = Survey(np.array([0.0, 100.0]), np.full(2, inc), np.array([0.0, d_a]))
    expected = math.acos(math.cos(inc) ** 2 + math.sin(inc) ** 2 * math.cos(d_a))
    assert s.dogleg[0] == pytest.approx(expected, rel=1e-13)


def test_side_load_on_a_uniform_build_in_closed_form():
    """Soft string on a build of rate b under tension T, weight w per length: the wall
    force per length is w sin I - T b (tension to the high side, weight to the low side),
    whose integral over a segment is (w / b)(cos I1 - cos I2) - T b dL."""
    R = 300.0
    b = 1 / R
    s = _build(R, 0.0, 2, 600.0)
    T, w = 20e3, 30.0
    for n in (20, 40):
        ends = np.linspace(100.0, 500.0, n + 1)
        got = side_loads(s, ends, tension=np.full(n, T), weight=w)
        i1, i2 = ends[:-1] * b, ends[1:] * b
        exact = np.abs((w / b) * (np.cos(i1) - np.cos(i2)) - T * b * np.diff(ends))
        # the segment formula samples sin I at the middle: off by (b dL)^2 / 24 of the weight
        dl = ends[1] - ends[0]
        assert np.allclose(got, exact, rtol=0, atol=w * dl * (b * dl) ** 2 / 20)
    # weightless: exactly the tension times the angle turned through (T b dL)
    got = side_loads(s, ends, tension=np.full(n, T), weight=0.0)
    assert np.allclose(got, T * b * np.diff(ends), rtol=1e-12)


def test_a_vertical_well_has_no_side_load():
    s = Survey(np.array([0.0, 1000.0, 2000.0]), np.zeros(3), np.zeros(3))
    ends = np.linspace(0.0, 2000.0, 11)
    assert np.all(side_loads(s, ends, tension=np.full(10, 5e4), weight=40.0) == 0.0)
    inc, _ = survey_at(s, ends)
    assert np.all(inc == 0.0)


def test_read_survey_in_field_units(tmp_path):
    path = tmp_path / "survey.csv"
    path.write_text("# exported survey\nMD [ft],Inc [deg],Azi [deg]\n0,0,0\n1000,0,0\n"
                    "2000,10,45\n3000,20,45\n")
    s = read_survey(path)
    assert s.md[-1] == pytest.approx(3000 * 0.3048)
    assert s.inc[-1] == pytest.approx(math.radians(20))
    assert s.azi[2] == pytest.approx(math.radians(45))


@pytest.mark.parametrize("text", [
    "MD [ft];Inc [deg];Azi [deg]\n0;0;0\n1000;0;0\n2000,5;10,25;45\n",  # decimal commas
    "MD [ft]\tInc [deg]\tAzi [deg]\r\n0\t0\t0\r\n1000\t0\t0\r\n2000.5\t10.25\t45\r\n",
    "\ufeffMD [ft],Inc [deg],Azi [deg]\n0,0,0\n1000,0,0\n2000.5,10.25,45\n",  # a BOM
    # a text report's aligned columns: names with spaces, two spaces or more between them
    "Measured Depth (ft)   Inclination (deg)   Azimuth (deg)   TVD (ft)\n"
    "      0.00                0.00               0.00           0.00\n"
    "   1000.00                0.00               0.00        1000.00\n"
    "   2000.50               10.25              45.00\n",
    # one space, the units bracketed after each name
    "MD (ft) Inc (deg) Azi (deg)\n0 0 0\n1000 0 0\n2000.5 10.25 45\n",
    # names, then their units on a line of their own (and a DLS column), as listings print
    "  MD      Inc     Azi     DLS\n (ft)    (°)     (°)  (°/100ft)\n  0   0   0   0\n"
    "  1000   0   0   0\n  2000.5   10.25   45   1.02\n",
])
def test_read_survey_as_other_programs_export_it(tmp_path, text):
    path = tmp_path / "survey.csv"
    path.write_text(text, encoding="utf-8")
    s = read_survey(path)
    assert s.md[-1] == pytest.approx(2000.5 * 0.3048, rel=1e-15)
    assert s.inc[-1] == pytest.approx(math.radians(10.25), rel=1e-15)
    assert s.azi[-1] == pytest.approx(math.radians(45), rel=1e-15)


# 100 deg/100 ft at most: 10 deg of inclination over 10.1 ft passes, over 9.9 ft does not
@pytest.mark.parametrize("body,why,line", [
    ("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n1000,0,0\n1010.1,10,0\n2000,10,0\n", None, None),
    ("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n1000,0,0\n1009.9,10,0\n2000,10,0\n",
     "sharper than 100 deg/100 ft", 4),
    ("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n1000,0,0\n1e308,10,0\n", "outside 0..49,213 ft",
     4),
    ("MD [m],Inc [deg],Azi [deg]\n0,0,0\n15001,0,0\n", "outside 0..49,213 ft", 3),
    ("MD [ft],Inc [deg],Azi [deg]\n-5,0,0\n100,0,0\n", "outside 0..49,213 ft", 2),
])
def test_depth_and_bend_bounds(tmp_path, body, why, line):
    path = tmp_path / "s.csv"
    path.write_text(body)
    if why is None:
        assert read_survey(path).md.size == 4
        return
    with pytest.raises(InputFileError, match=why) as err:
        read_survey(path)
    assert f"{path}:{line}: error:" in str(err.value)


@pytest.mark.parametrize("body,why,line", [
    ("MD,Inc,Azi\n0,0,0\n100,1,0\n", "name and unit needed", 1),
    ("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n0,1,0\n", "does not increase", 3),
    ("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n100,190,0\n", "inclination outside", 3),
    ("MD [m],Inc [deg],Azi [deg]\n0,0,0\n100,x,0\n", "finite numbers under MD, Inc, Azi", 3),
    ("MD [m],Inc [deg],Azi [deg]\n0,0,0\n", "at least two stations", None),
])
def test_bad_surveys_are_refused_at_their_line(tmp_path, body, why, line):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(InputFileError, match=why) as err:
        read_survey(path)
    if line is not None:
        assert f"{path}:{line}: error:" in str(err.value)


# --- surveys as exported by directional-survey programs: named columns in any order, ---
# --- other columns, units under the names, and a TVD column checked against MD/Inc/Azi ---

def _export_rows():
    """Vertical to 1,500 ft, a 3 deg/100 ft build to 45 deg, then held to 5,000 ft: MD, Inc
    and the TVD by hand (a circular arc: R sin(I) down over the build, cos(45) dMD after),
    rounded as exports round them (0.01 deg, 0.01 ft)."""
    R = 100 / math.radians(3.0)  # ft
    end_build = 1500 + 45 / 3 * 100  # 3,000 ft
    rows = []
    for md in range(0, 5001, 100):
        if md <= 1500:
            inc, tvd = 0.0, float(md)
        elif md <= end_build:
            inc = math.degrees((md - 1500) / R)
            tvd = 1500 + R * math.sin((md - 1500) / R)
        else:
            inc, tvd = 45.0, 1500 + R * math.sin(math.radians(45)) + \
                (md - end_build) * math.cos(math.radians(45))
        rows.append((md, round(inc, 2), 120.0, round(tvd, 2)))
    return rows


def test_a_full_export_reads_as_its_three_columns_and_its_tvd_checks(tmp_path):
    rows = _export_rows()
    full = tmp_path / "export.csv"
    full.write_text("Measured Depth (ft),Incl (\u00b0),Azimuth [deg],TVD (ft),N/S (ft),"
                    "E/W (ft),DLS (\u00b0/100ft)\n"
                    + "".join(f"{md},{inc},{azi},{tvd},0,0,\n" for md, inc, azi, tvd in rows),
                    encoding="utf-8")
    plain = tmp_path / "plain.csv"
    plain.write_text("MD [ft],Inc [deg],Azi [deg]\n"
                     + "".join(f"{md},{inc},{azi}\n" for md, inc, azi, _ in rows))
    a, b = read_survey(full), read_survey(plain)
    for x, y in ((a.md, b.md), (a.inc, b.inc), (a.azi, b.azi)):
        assert np.array_equal(x, y)
    # the hand TVD of the build's end, and the hold's: what the file says, to rounding
    tvd = a.positions[2] / 0.3048
    R = 100 / math.radians(3.0)
    assert tvd[30] == pytest.approx(1500 + R * math.sin(math.radians(45)), abs=0.5)


@pytest.mark.parametrize("header,units", [
    ("MD_ft,Inc_deg,Azi_deg", None),
    ("md ft;inc deg;azi deg", None),
    ("MD,Inc,Azi", "ft,deg,deg"),
    ("Azi (deg)\tMD (ft)\tInc (deg)", None),  # any order
    ("MD,TVD,Inc,Azi", "[ft],[ft],[deg],[deg]"),
])
def test_header_forms_of_field_exports(tmp_path, header, units):
    sep = ";" if ";" in header else "\t" if "\t" in header else ","
    order = [c.strip().split()[0].split("_")[0].split("(")[0].lower() for c in header.split(sep)]
    # two circular arcs of 1,000 ft, 10 deg each (radius R = 1000 / 10 deg in rad): down
    # R sin(10 deg), then R (sin 20 deg - sin 10 deg); at inclination 0 the azimuth is moot
    R = 1000 / math.radians(10)
    tvd = (0, round(R * math.sin(math.radians(10)), 2), round(R * math.sin(math.radians(20)), 2))
    values = {"md": (0, 1000, 2000), "inc": (0, 10, 20), "azi": (0, 45, 45), "tvd": tvd}
    body = header + "\n" + (units.replace(",", sep) + "\n" if units else "")
    body += "".join(sep.join(str(values[k][i]) for k in order) + "\n" for i in range(3))
    path = tmp_path / "s.csv"
    path.write_text(body)
    s = read_survey(path)
    assert np.allclose(s.md / 0.3048, [0, 1000, 2000], rtol=1e-12)
    assert np.allclose(np.degrees(s.inc), [0, 10, 20], rtol=1e-12)
    assert np.allclose(np.degrees(s.azi), [0, 45, 45], rtol=1e-12)


@pytest.mark.parametrize("body,why,line", [
    # a TVD column in metres under a header that says ft: refused where it strays
    ("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,0,0,0\n1000,0,0,304.8\n2000,0,0,609.6\n",
     "TVD column says 304.8 ft", 3),
    # inclination and azimuth swapped in the TVD's eyes: 45 deg held from the top
    ("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,45,0,0\n1000,45,0,1000\n", "minimum curvature", 3),
    ("MD (ft),MD (m),Inc (deg),Azi (deg)\n0,0,0,0\n", "two MD columns", 1),
    ("MD (ft),Inc (deg),TVD (ft)\n0,0,0\n100,1,100\n", "no Azi column", 1),
    ("MD,Inc,Azi\nft,deg,furlong\n0,0,0\n", "unit 'furlong' is not one of", 2),
    ("MD,Inc,Azi\n0,0,0\n100,1,0\n", "name and unit needed", 1),
    ("MD [ft],Inc [deg],Azi [deg],DLS\n0,0,0,\n100,1,\n", "finite numbers under MD, Inc, Azi", 3),
    ("MD,Inc,Azi\nft,deg\n0,0,0\n", "column 'Azi': name and unit needed", 2),
    ("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,0,0,0\n5000,0,0,1e308\n", "TVD 1e\\+308 ft", 3),
    (",".join(["x"] * 100_000) + "\n", "100000 columns in all", 1),
])
def test_export_mistakes_are_refused_at_their_line(tmp_path, body, why, line):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(InputFileError, match=why) as err:
        read_survey(path)
    assert f"{path}:{line}: error:" in str(err.value)
    assert len(str(err.value)) < 1200  # a 100,000-column header is not echoed whole


def test_a_station_without_a_tvd_is_read_and_the_others_checked(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,0,0,\n1000,0,0,1000\n"
                    "2000,0,0,\n")
    assert read_survey(path).md.size == 3
    path.write_text("MD (ft),Inc (deg),Azi (deg),TVD (ft)\n0,0,0,0\n1000,0,0,\n"
                    "2000,0,0,1500\n")  # 500 ft off at 2,000 ft: refused at its line
    with pytest.raises(InputFileError, match=r"says 1,500\.0 ft") as err:
        read_survey(path)
    assert f"{path}:4: error:" in str(err.value)


def test_a_tvd_without_a_unit_is_skipped_not_guessed(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("MD (ft),Inc (deg),Azi (deg),TVD\n0,0,0,0\n1000,0,0,304.8\n")
    assert read_survey(path).md[-1] == pytest.approx(304.8)


def _mc_tvd(md0: float, md1: float, inc0: float, inc1: float) -> float:
    """Minimum curvature's TVD step of a plane (constant-azimuth) arc, by hand: the
    dogleg is the inclination change, the ratio factor 2/b tan(b/2)."""
    b = abs(inc1 - inc0)
    rf = 1.0 if b == 0 else 2 / b * math.tan(b / 2)
    return (md1 - md0) / 2 * (math.cos(inc0) + math.cos(inc1)) * rf


def test_a_hole_that_climbs_out_of_the_ground_is_refused_at_its_station(tmp_path):
    # 20 deg at 300 ft, 120 deg at 1,500 ft (8.3 deg/100 ft), then 120 deg held: the hole
    # rises 1,750 ft over the last 3,500 ft, above the surface (its TVD by hand)
    r = math.radians
    tvd = (_mc_tvd(0, 300, 0, r(20)) + _mc_tvd(300, 1500, r(20), r(120))
           + _mc_tvd(1500, 5000, r(120), r(120)))
    assert tvd < 0
    path = tmp_path / "up.csv"
    path.write_text("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n300,20,0\n1500,120,0\n5000,120,0\n")
    with pytest.raises(InputFileError) as err:
        read_survey(path)
    text = str(err.value)
    assert f"{path}:5:" in text and "rises" in text and "MD 5,000.0 ft" in text
    assert f"{-tvd:,.1f} ft above the surface" in text
    # the same hole held at 95 deg stays underground (a toe-up lateral): read
    path.write_text("MD [ft],Inc [deg],Azi [deg]\n0,0,0\n3000,0,0\n4000,95,0\n5000,95,0\n")
    assert read_survey(path).md.size == 4


def test_a_tie_in_station_may_lie_below_the_surface_by_its_md(tmp_path):
    # a survey from a tie-in at 2,000 ft MD rising 500 ft is still underground
    path = tmp_path / "tie.csv"
    path.write_text("MD [ft],Inc [deg],Azi [deg]\n2000,90,0\n2400,110,0\n3900,110,0\n")
    assert read_survey(path).md[0] > 0


def test_aligned_columns_read_each_value_under_its_name(tmp_path):
    # a blank Inc cell in a space-aligned report would move the azimuth under Inc if the
    # values were taken in order: each stands under its name, so the station is refused
    # for its missing inclination, at its line
    path = tmp_path / "report.txt"
    path.write_text("MD (ft)   Inc (deg)   Azi (deg)\n0         0           0\n"
                    "1000      0           0\n2000                  45\n")
    with pytest.raises(InputFileError) as err:
        read_survey(path)
    assert f"{path}:4:" in str(err.value) and "finite numbers under MD, Inc, Azi" in str(
        err.value)
    # a value under no name, or two under one, is refused, not guessed
    path.write_text("MD (ft)   Inc (deg)   Azi (deg)\n0   0   0\n1000   0   0\n"
                    "2000                                45\n")
    with pytest.raises(InputFileError, match="stands under no column's name") as err:
        read_survey(path)
    assert f"{path}:4:" in str(err.value)
