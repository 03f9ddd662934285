"""Progress bars: one meaning for every ``progress`` argument of railss (tqdm).

``progress=True``: a bar on stderr; ``False``: none; ``None``: a bar only when stderr is a
terminal (tqdm's own ``disable=None``), so that a log file or a captured stream stays clean.
"""

import sys

__all__ = ["progress_bar"]


def progress_bar(iterable=None, *, desc, progress, total=None, initial=0, unit="it",
                 leave=True):
    """A ``tqdm.auto.tqdm`` bar on stderr, shown as ``progress`` says (module notes)."""
    if progress not in (True, False, None):
        raise ValueError(f"progress must be True, False or None, got {progress!r}")
    from tqdm.auto import tqdm  # imported when a bar is made: tqdm is not needed otherwise

    return tqdm(iterable, desc=desc, total=total, initial=initial, unit=unit, leave=leave,
                file=sys.stderr, dynamic_ncols=True,
                disable=None if progress is None else not progress)
