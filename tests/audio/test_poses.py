import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from earshot.angles import wrap_angle_rad
from earshot.poses import Pose, PoseTable, PoseTableError, read_pose_csv

HEADER = "t_s,x_m,y_m,yaw_rad\n"


def table(*rows: tuple[float, float, float, float]) -> PoseTable:
    columns = np.array(rows, dtype=np.float64).T
    return PoseTable(columns[0], columns[1], columns[2], columns[3])


def write_csv(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "poses.csv"
    path.write_text(text, encoding="utf-8")
    return path


def test_interpolates_position_and_yaw_linearly() -> None:
    poses = table((0.0, 1.0, 2.0, 0.0), (2.0, 3.0, -2.0, 1.0))
    assert poses.at(0.5) == Pose(1.5, 1.0, 0.25)
    assert poses.at(1.0) == Pose(2.0, 0.0, 0.5)


def test_rows_are_returned_exactly() -> None:
    poses = table((0.0, 1.5, 1.5, 0.6), (2.0, 1.5, 1.5, 0.6), (7.0, 2.0, 4.5, -0.2))
    assert poses.at(0.0) == Pose(1.5, 1.5, 0.6)
    assert poses.at(2.0) == Pose(1.5, 1.5, 0.6)
    assert poses.at(7.0) == Pose(2.0, 4.5, -0.2)


def test_two_equal_rows_mean_standing_still() -> None:
    poses = table((10.0, 3.5, 3.0, 0.1), (12.0, 3.5, 3.0, 0.1))
    for t_s in np.linspace(10.0, 12.0, 17):
        assert poses.at(float(t_s)) == Pose(3.5, 3.0, 0.1)


def test_outside_the_span_there_is_no_pose() -> None:
    poses = table((1.0, 0.0, 0.0, 0.0), (2.0, 1.0, 0.0, 0.0))
    assert poses.span_s == (1.0, 2.0)
    assert poses.at(0.999) is None
    assert poses.at(2.001) is None
    assert poses.at(math.nan) is None


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_times_far_outside_a_subnormal_gap_overflow_nothing() -> None:
    # Two rows 5e-324 s apart: a time 100 s later was interpolated over that gap before
    # being set aside, and overflowed (numpy's RuntimeWarning, an error here).
    poses = table((0.0, 1.0, 2.0, 0.5), (5e-324, 3.0, 4.0, 0.7))
    x_m, _, _, inside = poses.at_times(np.array([-100.0, 0.0, 5e-324, 100.0]))
    np.testing.assert_array_equal(inside, [False, True, True, False])
    np.testing.assert_array_equal(x_m, [np.nan, 1.0, 3.0, np.nan])


def test_yaw_across_pi_takes_the_shorter_arc() -> None:
    poses = table((0.0, 0.0, 0.0, 3.0), (1.0, 0.0, 0.0, -3.0))
    turn_rad = 2.0 * math.pi - 6.0
    middle = poses.at(0.5)
    assert middle is not None
    assert middle.yaw_rad == pytest.approx(math.pi)
    quarter = poses.at(0.25)
    assert quarter is not None
    assert quarter.yaw_rad == pytest.approx(3.0 + turn_rad / 4)
    late = poses.at(0.75)
    assert late is not None
    assert late.yaw_rad == pytest.approx(3.0 + 0.75 * turn_rad - 2.0 * math.pi)


def test_yaw_is_wrapped_into_half_open_interval() -> None:
    assert wrap_angle_rad(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(3.0 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle_rad(-0.5 - 4.0 * math.pi) == pytest.approx(-0.5)
    assert wrap_angle_rad(0.6) == 0.6
    poses = table((0.0, 0.0, 0.0, 7.0), (1.0, 0.0, 0.0, 7.0))
    still = poses.at(0.5)
    assert still is not None
    assert still.yaw_rad == pytest.approx(7.0 - 2.0 * math.pi)


def test_equal_times_are_a_step_to_the_later_row() -> None:
    poses = table((0, 0, 0, 0), (1.0, 1.0, 0, 0), (1.0, 5.0, 0, 0), (2.0, 6.0, 0, 0))
    assert poses.at(1.0) == Pose(5.0, 0.0, 0.0)
    assert poses.at(0.5) == Pose(0.5, 0.0, 0.0)
    assert poses.at(1.5) == Pose(5.5, 0.0, 0.0)


def test_a_single_row_is_a_pose_at_one_instant() -> None:
    poses = table((4.0, 1.0, 2.0, 0.5))
    assert poses.at(4.0) == Pose(1.0, 2.0, 0.5)
    assert poses.at(4.0001) is None


def test_vectorised_marks_outside_and_fills_nan() -> None:
    poses = table((0.0, 0.0, 0.0, 0.0), (2.0, 2.0, 4.0, 1.0))
    x_m, y_m, yaw_rad, inside = poses.at_times(np.array([-1.0, 0.0, 1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(inside, [False, True, True, True, False])
    np.testing.assert_array_equal(x_m, [np.nan, 0.0, 1.0, 2.0, np.nan])
    np.testing.assert_array_equal(y_m, [np.nan, 0.0, 2.0, 4.0, np.nan])
    np.testing.assert_array_equal(yaw_rad, [np.nan, 0.0, 0.5, 1.0, np.nan])


def test_constructor_refuses_unsorted_times() -> None:
    with pytest.raises(ValueError, match="non-decreasing"):
        table((1.0, 0, 0, 0), (0.5, 0, 0, 0))


finite = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)


def angular_distance_rad(a_rad: float, b_rad: float) -> float:
    return abs(math.remainder(a_rad - b_rad, 2.0 * math.pi))


@given(yaw0=finite, yaw1=finite, fraction=st.floats(min_value=0.0, max_value=1.0))
def test_yaw_moves_along_the_shorter_arc(yaw0: float, yaw1: float, fraction: float) -> None:
    poses = table((0.0, 0.0, 0.0, yaw0), (1.0, 0.0, 0.0, yaw1))
    pose = poses.at(fraction)
    assert pose is not None
    assert -math.pi < pose.yaw_rad <= math.pi
    shorter_arc_rad = angular_distance_rad(yaw1, yaw0)
    assert angular_distance_rad(pose.yaw_rad, yaw0) == pytest.approx(
        fraction * shorter_arc_rad, abs=1e-9
    )
    assert angular_distance_rad(pose.yaw_rad, yaw1) == pytest.approx(
        (1.0 - fraction) * shorter_arc_rad, abs=1e-9
    )


@given(
    rows=st.lists(
        st.tuples(st.floats(min_value=0.0, max_value=100.0), finite, finite, finite),
        min_size=1,
        max_size=8,
    ),
    times=st.lists(st.floats(min_value=-5.0, max_value=105.0), min_size=1, max_size=20),
)
def test_vectorised_agrees_with_scalar(
    rows: list[tuple[float, float, float, float]], times: list[float]
) -> None:
    poses = table(*sorted(rows))
    x_m, y_m, yaw_rad, inside = poses.at_times(np.array(times))
    for index, t_s in enumerate(times):
        pose = poses.at(t_s)
        assert (pose is not None) == inside[index]
        if pose is not None:
            assert (pose.x_m, pose.y_m, pose.yaw_rad) == (x_m[index], y_m[index], yaw_rad[index])


def test_reads_a_csv(tmp_path: Path) -> None:
    path = write_csv(tmp_path, HEADER + "0.0,1.0,2.0,0.5\r\n2.0,3.0,4.0,0.5\r\n\r\n")
    poses = read_pose_csv(path)
    assert len(poses) == 2
    assert poses.span_s == (0.0, 2.0)
    assert poses.at(1.0) == Pose(2.0, 3.0, 0.5)


def test_reads_the_example_pose_table(example_bundle: Path) -> None:
    poses = read_pose_csv(example_bundle / "r1_poses.csv")
    assert len(poses) == 8
    assert poses.span_s == (0.0, 23.0)
    assert poses.at(1.0) == Pose(1.5, 1.5, 0.6)


@pytest.mark.parametrize(
    ("text", "line", "problem"),
    [
        ("", 1, "header is '', it must be exactly 't_s,x_m,y_m,yaw_rad'"),
        ("t,x,y,yaw\n0,0,0,0\n", 1, "header is 't,x,y,yaw'"),
        ("t_s,x_m,y_m\n0,0,0\n", 1, "header is 't_s,x_m,y_m'"),
        (HEADER + "0,0,0\n", 2, "has 3 values, expected 4"),
        (HEADER + "0,0,0,0\n1,0,0,0,0\n", 3, "has 5 values, expected 4"),
        (HEADER + "0,0,abc,0\n", 2, "y_m 'abc' is not a number"),
        (HEADER + "0,0,0,\n", 2, "yaw_rad '' is not a number"),
        (HEADER + "0,nan,0,0\n", 2, "x_m 'nan' is not a finite number"),
        (HEADER + "inf,0,0,0\n", 2, "t_s 'inf' is not a finite number"),
        (
            HEADER + "0,0,0,0\n2,0,0,0\n\n1,0,0,0\n",
            5,
            "t_s 1.0 is earlier than t_s 2.0 on line 3; rows must be sorted by t_s",
        ),
    ],
)
def test_refuses_bad_csv_naming_file_and_line(
    tmp_path: Path, text: str, line: int, problem: str
) -> None:
    path = write_csv(tmp_path, text)
    with pytest.raises(PoseTableError) as caught:
        read_pose_csv(path)
    assert caught.value.line == line
    assert problem in caught.value.problem
    assert str(caught.value).startswith(f"{path}: line {line}: ")


def test_refuses_a_table_without_rows(tmp_path: Path) -> None:
    path = write_csv(tmp_path, HEADER + "\n")
    with pytest.raises(PoseTableError) as caught:
        read_pose_csv(path)
    assert str(caught.value) == f"{path}: has a header but no pose rows"


def test_refuses_a_file_that_is_not_text(tmp_path: Path) -> None:
    path = tmp_path / "poses.csv"
    path.write_bytes(b"\xff\xfe\x00binary")
    with pytest.raises(PoseTableError, match="cannot be read as CSV text"):
        read_pose_csv(path)


def test_accepts_equal_times(tmp_path: Path) -> None:
    path = write_csv(tmp_path, HEADER + "0,0,0,0\n1,1,0,0\n1,1,0,0\n")
    assert len(read_pose_csv(path)) == 3
