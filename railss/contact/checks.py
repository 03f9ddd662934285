"""The check of arrays of numbers the contact functions take (single numbers go through
railss._validate.number). Imports only railss._validate.
"""

import numpy as np

from .. import _validate

__all__ = ["number_array"]


def number_array(value, name, unit):
    """``value`` (a number or an array_like of numbers) as a float array, never bools or strings.

    Parameters
    ----------
    value : object
        The value to check.
    name, unit : str
        For the message, e.g. ``"amplitudes"``, ``"m"``.

    Raises
    ------
    ValueError
        Anything but real numbers (a bool inside a list too: numpy would make it 1.0).
    """
    array = np.asarray(value)
    if hasattr(value, "dtype") and array.dtype.kind in "iuf":  # numpy, pandas: typed already
        return array.astype(float)
    items = np.asarray(value, dtype=object).ravel()
    if array.dtype.kind not in "iufO" or any(isinstance(x, (bool, np.bool_, str, bytes))
                                             for x in items):
        raise ValueError(f"{name} must be numbers [{unit}], got {_validate.show(value)}")
    try:
        return np.array([_validate.number(x, name, unit, finite=False) for x in items],
                        dtype=float).reshape(array.shape)
    except ValueError:
        raise ValueError(f"{name} must be numbers [{unit}], got {_validate.show(value)}") from None
