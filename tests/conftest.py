"""Shared test set-up: a non-interactive matplotlib backend, so figures render headless, the
hypothesis profiles of the fuzzing suite (tests/fuzz_test.py), and the slow marker of the
docstring examples that take seconds."""

import os

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# ci: bounded and reproducible, the default; long: by hand, RAILSS_FUZZ=long python -m pytest
settings.register_profile("ci", max_examples=30, deadline=None, derandomize=True,
                          database=None, print_blob=True)
settings.register_profile("long", max_examples=2000, deadline=None, print_blob=True)
settings.load_profile(os.environ.get("RAILSS_FUZZ", "ci"))


#: Docstring examples (run by --doctest-modules, pyproject.toml) that take seconds: the fast
#: subset (-m "not slow") leaves them out. tests/docs_test.py checks that each still exists.
SLOW_DOCTESTS = {"railss.sobol.sobol_indices", "railss.variants.parameter_study"}


def pytest_collection_modifyitems(items):
    for item in items:
        if isinstance(item, pytest.DoctestItem) and item.name in SLOW_DOCTESTS:
            item.add_marker(pytest.mark.slow)
