"""hexapod_ros.tools.table_format: the one markdown and fixed-width table formatter."""

from __future__ import annotations

import math

import pytest

from hexapod_ros.tools import course, course_report
from hexapod_ros.tools.benchmark import Row, rows_table
from hexapod_ros.tools.table_format import cell, format_table, markdown_row, markdown_table


@pytest.mark.parametrize(
    ('value', 'text'),
    [(1.23456, '1.235'), (math.nan, 'n/a'), (12345.0, '1.23e+04'), (0.0004, '0.0004'),
     (0.0, '0.000'), (3, '3'), ('x', 'x')],
)
def test_cell(value, text):
    assert cell(value) == text, f'{value!r} should be written {text!r}, got {cell(value)!r}'


def test_markdown_table():
    md = markdown_table(['a', 'b'], [[1.23456, 'x'], [float('nan'), 2]])
    assert md.splitlines() == ['| a | b |', '| --- | --- |', '| 1.235 | x |', '| n/a | 2 |'], md


def test_markdown_table_right_aligned_columns():
    md = markdown_table(['a', 'b', 'c'], [], right=(1, 2))
    assert md.splitlines()[1] == '| --- | ---: | ---: |', md


def test_markdown_row_is_a_line_of_the_table():
    rows = [[1.23456, 'x'], [float('nan'), 2]]
    lines = markdown_table(['a', 'b'], rows).splitlines()
    assert [markdown_row(r) for r in rows] == lines[2:], lines


def test_course_rows_use_it():
    m = course.CourseMetrics(
        section=(0.5, 2.0), crossed=True, section_time=9.0, section_speed=0.15, distance=2.754,
        falls=0, tilt_p95_deg=1.954, tilt_max_deg=3.66, height_mean=0.1221, height_min=0.1117,
        height_max=0.1423, slip_p95=0.0021, slip_max=0.0035, slip_stances=40,
        support_share=(0.0, 0.0, 0.19, 0.8, 0.01, 0.0, 0.0), support_min=1, reach_ticks=0,
        unreachable_ticks=0, limited_ticks=0)
    r = course.CourseResult({'terrain': 'ramp', 'abilities': 'on'}, m, 1.0)
    cells = course_report.row_cells(r, 0.1875)
    assert len(cells) == len(course_report.COLUMNS), cells
    assert markdown_row(cells) == (
        '| on | 2.75 | yes | 0.150 (80 %) | 0 | 1.95 | 3.66 | 122 (112 .. 142) | 2.1 / 3.5 | 1 '
        '| 19 / 80 / 1 / 0 / 0 |'), cells
    assert course_report.row_cells(r, 0.0)[3] == '0.150 (nan %)', 'no flat speed: no share'
    assert course._row(r, 0.1875) == '| ramp ' + markdown_row(cells), 'the printed row'


def test_format_table_pads_columns():
    txt = format_table(['name', 'v'], [['long name', 1.0]])
    assert txt.splitlines() == ['name       v    ', '---------  -----', 'long name  1.000'], txt


def test_benchmark_rows_use_it():
    rows = [Row('k', 'steps', 12345.6, 'steps/s', 'best of 3'), Row('n', 'x', math.nan, '')]
    md = rows_table(rows)
    assert md.splitlines() == [
        '| metric | value | unit | how |',
        '| --- | ---: | --- | --- |',
        '| steps | 12,346 | steps/s | best of 3 |',
        '| x | n/a |  |  |',
    ], md
