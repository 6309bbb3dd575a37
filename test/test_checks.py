"""hexapod_ros.core.checks: what the core takes as numbers from outside (pure numpy, no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from hexapod_ros.core.checks import float_array, is_array, is_numeric


def test_a_float64_array_is_its_own_float_array() -> None:
    a = np.arange(6.0)
    assert float_array(a) is a, "a message's float64 array should be taken as is, not copied"


@pytest.mark.parametrize('value, expected', [
    ([1, 2.5], [1.0, 2.5]), ((True, False), [1.0, 0.0]), (np.arange(3, dtype=np.int16), [0, 1, 2]),
    (np.array([0.5], np.float32), [0.5]), (3, 3.0), ([[1, 2], [3, 4]], [[1, 2], [3, 4]]),
])
def test_numbers_become_float64(value, expected) -> None:
    got = float_array(value)
    assert got is not None and got.dtype == np.float64 and got.tolist() == expected, (
        f'{value!r} should give the float64 array {expected}, got {got!r}')


@pytest.mark.parametrize('value', [['1', '2'], 'abc', None, [1.0, [2.0]], {'a': 1}, [1j]])
def test_what_is_no_numbers_is_refused(value) -> None:
    assert not is_numeric(value) and float_array(value) is None, (
        f'{value!r} holds no real numbers: expected None')


def test_is_array_needs_the_dtype_and_the_shape() -> None:
    a = np.zeros(6, bool)
    assert is_array(a, np.bool_, (6,))
    assert not is_array(a, np.float64, (6,)), 'wrong dtype'
    assert not is_array(a, np.bool_, (5,)), 'wrong shape'
    assert not is_array([False] * 6, np.bool_, (6,)), 'a list is no ndarray'
