"""The common part of railss's table results (python-control's convention, docs/architecture.md):
a frozen dataclass whose context (vehicle, speed range, parameter, profiles, ...) is its
attributes, with ``to_pandas()``, a stand-alone DataFrame with that context as constant
columns, ``.plot()`` (each subclass's own), and column access ``result["column"]`` and
``len(result)`` on the rows, nothing else DataFrame-like.

A utility: it imports nothing of railss. :class:`ResultTable` is the base of the stability,
contact, parameter-study and Sobol' results; it is not exported from ``railss``.
"""

import dataclasses
import typing

import numpy as np
import pandas as pd

__all__ = ["ResultTable", "context_value"]


@dataclasses.dataclass(frozen=True, eq=False)
class ResultTable:
    """Rows of a result and its context.

    A subclass lists in ``CONTEXT`` the names of its attributes that :meth:`to_pandas` writes
    as constant columns (after the rows' own columns), so that a copy read back from CSV
    knows what it is about.

    Attributes
    ----------
    table : pandas.DataFrame
        The rows alone, without the context columns.
    """

    table: pd.DataFrame = dataclasses.field(repr=False)
    CONTEXT: typing.ClassVar[tuple] = ()

    def __getitem__(self, column):
        """A copy of one column of the rows (``pandas.Series``)."""
        return self.table[column].copy()

    def __len__(self):
        """The number of rows."""
        return len(self.table)

    def to_pandas(self):
        """A new DataFrame that stands alone: the rows, then the context as constant
        columns (``CONTEXT``); no ``DataFrame.attrs``."""
        table = self.table.copy()
        for key in self.CONTEXT:
            table[key] = getattr(self, key)
        return table


def context_value(result, name, default=None):
    """What a result is about: its attribute ``name``, or, for a DataFrame (a result's
    ``to_pandas()``, or such a table read back from CSV), the one value of its constant column
    ``name``; else ``default``. The plots read their labels this way from either form."""
    if isinstance(result, pd.DataFrame):
        if name in result.columns:
            values = pd.unique(result[name].dropna())
            if len(values) == 1:
                value = values[0]
                return value.item() if isinstance(value, np.generic) else value
        return default
    value = getattr(result, name, None)
    return default if value is None else value
