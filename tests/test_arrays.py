"""The evaluation code's one input check, dgcrl_ref.arrays.finite_array."""
import numpy as np
import pytest

from dgcrl_ref.arrays import finite_array


def test_integers_become_float64_and_the_input_is_not_aliased():
    values = np.array([[1, 2], [3, 4]])
    arr = finite_array(values, "x", 2)
    assert arr.dtype == np.float64 and arr.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    arr[0, 0] = 9.0
    assert values[0, 0] == 1


def test_at_least_accepts_more_dimensions():
    assert finite_array(np.zeros((2, 3, 4)), "x", 2, at_least=True).shape == (2, 3, 4)
    with pytest.raises(ValueError, match="x must be at least 2-D"):
        finite_array(np.zeros(3), "x", 2, at_least=True)


@pytest.mark.parametrize("values, message", [
    (np.zeros((2, 2)), "curves must be 1-D, got shape \\(2, 2\\)"),
    ([], "curves is empty"),
    (np.array(["a", "b"]), "real numbers, got dtype <U1"),
    (np.array([True, False]), "real numbers, got dtype bool"),
    (np.array([1 + 2j]), "real numbers, got dtype complex128"),
    (np.array([1.0, None], dtype=object), "real numbers, got dtype object"),
    ([1.0, np.nan], "curves contains NaN or inf"),
    ([1.0, -np.inf], "curves contains NaN or inf"),
])
def test_refused_input_names_the_array(values, message):
    with pytest.raises(ValueError, match=message):
        finite_array(values, "curves", 1)
