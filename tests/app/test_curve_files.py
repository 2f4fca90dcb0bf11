"""The curve files: RASP .eng thrust curves and Mach,Cd drag CSV, and every
bad input as one line naming the file and the line."""

import pytest

from app.curve_files import CurveFileError, parse_drag_csv, parse_eng
from sim import DragCurve
from sim.bounds import MAX_CURVE_POINTS

# A RASP file as motor databases publish them: comments, a header, points.
ENG = """; a made-up 122 mm motor for the tests
; name dia len delays prop total maker
M23600 122 1800 P 20.5 32.0 OCS ; the header's own comment
0.05 20000
0.5 24000   ; a comment after a point
1.2 24500
1.67 21000
"""


def test_a_rasp_file_is_read_with_its_header_and_a_zero_prepended():
    motor = parse_eng(ENG, "m.eng")
    assert (motor.name, motor.diameter_mm, motor.length_mm, motor.delays) == (
        "M23600",
        122.0,
        1800.0,
        "P",
    )
    assert (motor.propellant_mass_kg, motor.total_mass_kg, motor.maker) == (20.5, 32.0, "OCS")
    curve = motor.curve
    assert curve.times_s == (0.0, 0.05, 0.5, 1.2, 1.67)  # (0, 0) prepended
    assert curve.thrusts_n == (0.0, 20000.0, 24000.0, 24500.0, 21000.0)


def test_a_point_at_zero_is_used_as_written():
    text = "C 122 1800 0 20.5 32 X\n0 23600\n1.67 23600\n"
    curve = parse_eng(text, "c.eng").curve
    assert curve.times_s == (0.0, 1.67) and curve.thrusts_n == (23600.0, 23600.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "M 122 1800 P 20.5 32 X\n0.1 10\n0.1 20\n",
            "c.eng: line 3: time 0.1 s is not after 0.1 s",
        ),
        ("M 122 1800 P 20.5 32 X\n0.1 -5\n", "c.eng: line 2: time and thrust must be >= 0"),
        ("M 122 1800 P 20.5 32 X\n0.1 ten\n", "c.eng: line 2: expected a time and a thrust"),
        ("M 122 1800 P 20.5 32 X\n", "c.eng: the curve is empty"),
        ("; only comments\n", "c.eng: no motor header"),
        ("0.1 10\n", "c.eng: line 1: a data point before the motor's header"),
        ("M 122 1800 P 20.5 X\n0.1 10\n", "c.eng: line 1: the header needs 7 fields"),
        ("M 122 1800 P 20.5 32 X\n0.1 10\nN 1 2 3 4 5 Y\n", "c.eng: line 3: a second motor"),
        ("M 122 1800 P 40 32 X\n0.1 10\n", "the propellant (40 kg) must be less"),
        ("M 122 1800 P 20.5 32 X\n0.1 0\n0.5 0\n", "the curve gives no impulse"),
        ("M 122 -1 P 20.5 32 X\n0.1 10\n", "must be numbers > 0"),
        ("M 122 1800 P 20.5 32 X\n0.1 inf\n", "c.eng: line 2: time and thrust must be finite"),
        (
            "M 122 1800 P 20.5 32 X\n0.1 10\nnan 5\n",
            "c.eng: line 3: time and thrust must be finite numbers, got 'nan 5'",
        ),  # not a header
        # sim's bounds of a curve, in the same one line
        ("M 122 1800 P 20.5 32 X\n0.1 2e6\n", "c.eng: line 2: 0.1 s, 2e+06 N is beyond a motor"),
        ("M 122 1800 P 20.5 32 X\n130 10\n", "c.eng: line 2: 130 s, 10 N is beyond a motor"),
    ],
)
def test_a_bad_rasp_file_is_one_line_naming_the_file_and_the_line(text, message):
    with pytest.raises(CurveFileError) as info:
        parse_eng(text, "c.eng")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_curve_longer_than_a_unit_holds_is_refused():
    points = "".join(f"{0.01 * (i + 1):.2f} 100\n" for i in range(MAX_CURVE_POINTS))
    with pytest.raises(CurveFileError, match=f"more than the {MAX_CURVE_POINTS}"):
        parse_eng("M 122 1800 P 20.5 32 X\n" + points, "long.eng")  # + (0, 0): one too many


def test_a_drag_csv_with_a_header_and_comments():
    text = "# from a wind tunnel\nmach,cd\n0.0, 0.40\n0.8,0.42 # subsonic\n1.2,0.65\n3.0,0.38\n"
    assert parse_drag_csv(text, "cd.csv") == DragCurve(
        mach=(0.0, 0.8, 1.2, 3.0), drag_coefficients=(0.40, 0.42, 0.65, 0.38)
    )
    one = DragCurve(mach=(0.5,), drag_coefficients=(0.99,))  # a constant
    assert parse_drag_csv("0.5,0.99\n", "one.csv") == one


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("mach,cd\n0.5,0.4\n0.5,0.5\n", "cd.csv: line 3: Mach 0.5 is not above 0.5"),
        ("0.5,0.4\n0.9,-0.1\n", "cd.csv: line 2: Mach and Cd must be >= 0"),
        ("mach,cd\n0.5,0.4\nfast,0.5\n", "cd.csv: line 3: expected Mach,Cd"),
        ("mach,cd\n", "cd.csv: the curve is empty"),
        ("mach,cd,note\n", "cd.csv: the curve is empty"),  # (its one line is the header)
        ("0.5,0.4,0.3\n", "cd.csv: line 1: expected Mach,Cd"),  # numbers: not a header
        ("0.0,0.30,\n0.8,0.32\n", "cd.csv: line 1: expected Mach,Cd, got '0.0,0.30,'"),
        ("0.5,3.5\n", "cd.csv: line 1: Mach 0.5, Cd 3.5: allowed Mach [0, 10], Cd [0, 3]"),
        ("0.5,0.4\n12,0.4\n", "cd.csv: line 2: Mach 12, Cd 0.4: allowed"),
    ],
)
def test_a_bad_drag_csv_is_one_line_naming_the_file_and_the_line(text, message):
    with pytest.raises(CurveFileError) as info:
        parse_drag_csv(text, "cd.csv")
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_byte_order_mark_is_not_part_of_the_first_line():
    assert parse_drag_csv("\ufeff0.0,0.30\n0.8,0.32\n", "bom.csv").mach == (0.0, 0.8)
    assert parse_eng("\ufeffM 122 1800 P 20.5 32 X\n0.1 10\n", "bom.eng").name == "M"


def test_a_file_too_large_is_refused_before_it_is_read():
    with pytest.raises(CurveFileError, match="larger than 64 KB"):
        parse_drag_csv("0.5,0.4\n" * 10_000, "big.csv")
