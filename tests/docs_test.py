"""The examples in railss's docstrings: pytest runs them (``--doctest-modules`` over
``railss/``, pyproject.toml), every module found by walking the package. Here: collecting them
is safe (importing any module of railss prints nothing, writes nothing and needs no dask), and
the slow ones that conftest.py names still exist."""

import doctest
import importlib
import os
import subprocess
import sys
from pathlib import Path

import railss

from conftest import SLOW_DOCTESTS

IMPORT_ALL = """
import sys
sys.modules["dask"] = sys.modules["distributed"] = None  # the optional extra: not needed
import pkgutil, railss
for info in pkgutil.walk_packages(railss.__path__, "railss."):
    __import__(info.name)
print(len(list(pkgutil.walk_packages(railss.__path__, "railss."))), end="")
"""


def test_importing_every_module_has_no_side_effect_and_needs_no_dask(tmp_path):
    here = str(Path(railss.__file__).parents[1])  # this railss, whatever the directory
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([here, os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", IMPORT_ALL], capture_output=True, text=True,
                          cwd=tmp_path, env=env)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) > 20 and done.stderr == ""  # nothing printed but the count
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_slow_doctests_exist():
    for name in SLOW_DOCTESTS:
        module = importlib.import_module(name.rpartition(".")[0])
        assert name in {t.name for t in doctest.DocTestFinder().find(module) if t.examples}
