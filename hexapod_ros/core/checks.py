"""How the core takes numbers from outside (message fields, callers' arguments): the one test
of "these are numbers" and the conversion to a float array that the checks of the gait, the
sensing, the levelling and the sim share.

A message's numbers arrive as a float64 ndarray, which is its own float array: the common
case costs one type test and no conversion.  Pure numpy; no ROS.
"""

from __future__ import annotations

import numpy as np

__all__ = ['float_array', 'is_array', 'is_numeric']


def is_numeric(value: object) -> bool:
    """True for values ``np.asarray`` turns into numbers (bool, int, float: not strings, not
    ragged lists, not objects)."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        return False
    return a.dtype.kind in 'biuf'


def is_array(value: object, dtype: type, shape: tuple[int, ...]) -> bool:
    """True for an ndarray of ``dtype`` and ``shape`` (what a check would turn it into)."""
    return isinstance(value, np.ndarray) and value.dtype == dtype and value.shape == shape


def float_array(value: object) -> np.ndarray | None:
    """``value`` as a float64 ndarray (``value`` itself when it already is one: not a copy), or
    None unless it holds numbers (:func:`is_numeric`)."""
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    return np.asarray(value, dtype=float) if is_numeric(value) else None
