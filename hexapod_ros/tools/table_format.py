"""Tables as text: GitHub markdown and fixed-width columns for a terminal, one formatter each.

Every table the tools print or write (the demo's report, ``hexapod_benchmark``,
``scripts/soak.py``, ``hexapod_course``) goes through :func:`markdown_table` (or, a row at a
time as it is measured, :func:`markdown_row`) or :func:`format_table`. A cell given as a string
is written as it is; a float gets three decimals (``n/a`` for NaN, three significant digits
when it is very large or very small); anything else is ``str()``-ed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ['cell', 'format_table', 'markdown_row', 'markdown_table']


def cell(value: object) -> str:
    """The text of one cell (see the module docstring)."""
    if isinstance(value, float):
        if math.isnan(value):
            return 'n/a'
        if abs(value) >= 1e3 or (value != 0 and abs(value) < 1e-3):
            return f'{value:.3g}'
        return f'{value:.3f}'
    return str(value)


def markdown_table(
    headers: Sequence[str],
    rows: Sequence[Sequence[object]],
    right: Sequence[int] = (),
) -> str:
    """A GitHub markdown table.

    :param headers: the column titles.
    :param rows: the cells, one sequence per row (:func:`cell` turns each into text).
    :param right: indices of the columns aligned right (numbers), the others left.
    """
    rule = ['---:' if i in right else '---' for i in range(len(headers))]
    return '\n'.join(markdown_row(r) for r in (headers, rule, *rows))


def markdown_row(cells: Sequence[object]) -> str:
    """One line of a GitHub markdown table: ``| a | b |`` (:func:`cell` turns each into text)."""
    return '| ' + ' | '.join(cell(c) for c in cells) + ' |'


def format_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """The same table as fixed-width text for a terminal (columns padded, a dashed rule)."""
    cells = [list(headers)] + [[cell(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    fmt = '  '.join(f'{{:<{w}}}' for w in widths)
    lines = [fmt.format(*cells[0]), '  '.join('-' * w for w in widths)]
    lines += [fmt.format(*r) for r in cells[1:]]
    return '\n'.join(lines)
