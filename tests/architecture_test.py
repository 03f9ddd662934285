"""The house rules of docs/architecture.md, checked on the source: imports point down only.

Every import of a railss module, at module level or inside a function, is read from the
syntax tree (ast) of every file under railss/, so a new upward import fails here, whoever
writes it. The one exception is python-control's: a result's ``.plot()`` method may import
its plot module.
"""

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "railss"

#: The layers of docs/architecture.md, lowest first. A module may import only modules of a
#: lower layer; modules of one layer do not know each other. Inside a package (model/,
#: stability/, contact/) the modules may import each other, without a cycle.
LAYERS = (
    ("utilities", ("_validate", "_files", "_dense", "_progress", "_plotting", "_results", "config")),
    ("parameters and contact", ("vehicle", "contact")),
    ("loading", ("vehicle_file",)),
    ("model", ("model",)),
    ("excitation", ("track",)),
    ("stability", ("stability",)),
    ("response", ("response",)),
    ("nonlinear hunting", ("hunting",)),
    ("designs", ("designs",)),
    ("parameter studies", ("variants",)),
    ("sensitivity", ("sobol",)),
    ("the study", ("study",)),
    ("plots", ("stability_plot", "response_plot", "contact_plot", "variants_plot",
               "hunting_plot")),
    ("rendering", ("report_html", "study_file")),
    ("command line", ("cli",)),
)
RANK = {unit: rank for rank, (_, units) in enumerate(LAYERS) for unit in units}


def _module_name(path):
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _resolve(module, node):
    """The absolute names a ``from ... import``/``import`` node brings in (railss ones only)."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names if alias.name.split(".")[0] == "railss"]
    is_package = (PACKAGE.parent / Path(*module.split("."))).is_dir()
    base = module.split(".") if is_package else module.split(".")[:-1]
    if node.level:
        base = base[: len(base) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if target.split(".")[0] != "railss":
        return []
    if node.module is None or target == "railss":  # from . import x: a module, or a name
        return [f"{target}.{alias.name}" if _is_module(f"{target}.{alias.name}")
                else _home(target, alias.name) for alias in node.names]
    return [target]


def _home(package, name):
    """The module a name imported from a package comes from: ``from .. import
    critical_speed`` in railss/model/ is an import of railss.stability, whatever path the
    lazy railss/__init__ takes to it."""
    value = getattr(importlib.import_module(package), name, None)
    home = getattr(value, "__module__", None)
    return home if home and home.startswith("railss.") else package


def _is_module(name):
    path = PACKAGE.parent / Path(*name.split("."))
    return path.is_dir() or path.with_suffix(".py").is_file()


class _Imports(ast.NodeVisitor):
    """Every railss import of a file, with whether it sits inside a method ``plot`` of a
    class (a result's)."""

    def __init__(self, module):
        self.module, self.found, self.stack = module, [], []

    def visit_ClassDef(self, node):
        self.stack.append("class")
        self.generic_visit(node)
        self.stack.pop()

    def visit_FunctionDef(self, node):
        # a method named plot: a function "plot" directly inside a class
        self.stack.append("method plot" if node.name == "plot" and self.stack[-1:] == ["class"]
                          else f"function {node.name}")
        self.generic_visit(node)
        self.stack.pop()

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_Import(self, node):
        self._add(node)

    def visit_ImportFrom(self, node):
        self._add(node)

    def _add(self, node):
        for target in _resolve(self.module, node):
            self.found.append((target, node.lineno, "method plot" in self.stack))


def _imports():
    """``{module: [(imported module, line, inside plot())]}`` over every file of railss/."""
    table = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = _module_name(path)
        visitor = _Imports(module)
        visitor.visit(ast.parse(path.read_text(encoding="utf-8"), str(path)))
        table[module] = visitor.found
    return table


def _unit(module):
    """The layer unit of a module: ``railss.stability.crossings`` -> ``stability``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def test_every_module_belongs_to_a_layer():
    units = {_unit(m) for m in _imports()} - {None}
    assert units <= set(RANK), f"modules in no layer of docs/architecture.md: {units - set(RANK)}"


def test_imports_point_down_only():
    upward = []
    for module, found in _imports().items():
        unit = _unit(module)
        for target, line, in_plot in found:
            other = _unit(target)
            if unit is None or other is None or other == unit:
                continue  # railss/__init__ (lazy), or inside one package (next test)
            if RANK[other] < RANK[unit]:
                continue
            if in_plot and other.endswith("_plot"):
                continue  # a result's .plot() draws itself with its plot module
            upward.append(f"{module}:{line} imports {target} "
                          f"({LAYERS[RANK[unit]][0]} -> {LAYERS[RANK[other]][0]})")
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_no_import_cycle_inside_a_package():
    graph = {}
    for module, found in _imports().items():
        unit = _unit(module)
        graph[module] = {t for t, _, in_plot in found
                         if _unit(t) == unit and t != module and not in_plot}
    state = {}

    def visit(node, path):
        state[node] = "open"
        for nxt in graph.get(node, ()):
            if state.get(nxt) == "open":
                pytest.fail("import cycle: " + " -> ".join(path + [nxt]))
            if nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"

    for node in graph:
        if node not in state:
            visit(node, [node])


def test_the_import_check_sees_a_lazy_name_and_a_plot_outside_a_class():
    """``from .. import critical_speed`` in the model is an upward import of stability; a
    module-level function named plot is no result's method."""
    tree = ast.parse("from .. import critical_speed\n"
                     "def plot():\n    from .. import stability_plot\n"
                     "class R:\n    def plot(self):\n        from .. import stability_plot\n")
    visitor = _Imports("railss.model.bodies")
    visitor.visit(tree)
    assert visitor.found == [("railss.stability.critical", 1, False),
                             ("railss.stability_plot", 3, False),
                             ("railss.stability_plot", 6, True)]


def test_no_private_name_of_another_module():
    """``from .x import _helper``: a module's private helpers are its own (the utilities'
    modules themselves, ``from . import _files``, are documented internal modules)."""
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = _module_name(path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module is not None:
                for alias in node.names:
                    if alias.name.startswith("_") and _resolve(module, node):
                        offenders.append(f"{module}:{node.lineno} {alias.name}")
    assert not offenders, offenders


def test_the_vehicle_layer_loads_alone():
    code = ("import sys, railss.vehicle; "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('railss'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert set(loaded) == {"railss", "railss._files", "railss._validate", "railss.vehicle"}


def test_the_contact_layer_knows_no_vehicle():
    code = ("import sys, railss.contact; "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('railss'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert not {m for m in loaded if m.split(".")[1:2] and m.split(".")[1] in
                ("vehicle", "vehicle_file", "model", "stability")}, loaded


def _readme_api():
    """``[(name, modules)]`` of README.md's API table: each name of its second column, in
    backticks, with the modules of its first."""
    text = (PACKAGE.parent / "README.md").read_text(encoding="utf-8")
    table = text[text.index("### The API in one screen"):].split("\n\n")
    rows = next(block for block in table if block.startswith("| module |")).splitlines()[2:]
    found = []
    for row in rows:
        modules, names = row.split("|")[1:3]
        found += [(name, re.findall(r"`([\w.]+)`", modules))
                  for name in re.findall(r"`([A-Za-z_]\w*)`", names)]
    return found


def test_the_public_surface_is_the_readme_api_table():
    import railss

    table = _readme_api()
    documented = [name for name, _ in table]
    assert len(documented) == len(set(documented)), "a name stands twice in the README table"
    assert set(railss.__all__) == set(documented), (
        f"in railss.__all__ only: {sorted(set(railss.__all__) - set(documented))}; "
        f"in the README only: {sorted(set(documented) - set(railss.__all__))}")
    for name, modules in table:  # each one imports, from railss and from its module
        assert any(hasattr(importlib.import_module(m), name) for m in modules), (name, modules)
        assert getattr(railss, name) is not None, name


#: The documented internal modules (docs/architecture.md, "utilities") that tests may use.
INTERNAL_MODULES = ("railss._files", "railss._validate", "railss._dense", "railss._progress")


def _private_uses(tree):
    """``(line, dotted name)`` of every private railss helper a test or script file reaches:
    ``from railss.x import _y``, ``railss.x._y``, ``x._y`` for a module ``x`` imported from
    railss, and ``setattr(x, "_y", ...)`` (monkeypatch) on such a module."""
    bound = {"railss": "railss"}  # local name -> the railss module or name it stands for
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("railss"):
            bound.update({a.asname or a.name: f"{node.module}.{a.name}" for a in node.names})
        elif isinstance(node, ast.Import):
            bound.update({a.asname: a.name for a in node.names
                          if a.asname and a.name.startswith("railss")})

    def dotted(node):
        parts = []
        while isinstance(node, ast.Attribute):
            parts.append(node.attr)
            node = node.value
        if isinstance(node, ast.Name) and node.id in bound:
            return ".".join([bound[node.id]] + parts[::-1])
        return None

    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("railss"):
            found += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
        elif isinstance(node, ast.Attribute):
            found.append((node.lineno, dotted(node)))
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "setattr"
              and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant)
              and isinstance(node.args[1].value, str)):
            target = dotted(node.args[0])
            found.append((node.lineno, target and f"{target}.{node.args[1].value}"))
    return [(line, name) for line, name in found if name and any(
        part.startswith("_") and not part.startswith("__") for part in name.split(".")[1:])
        and not name.startswith(INTERNAL_MODULES)]


def test_tests_and_scripts_use_no_private_helper():
    """Tests and benchmarks use the public API or a documented internal module, so a move
    inside railss breaks neither (a private helper is a module's own business)."""
    offenders = []
    for path in sorted(list((PACKAGE.parent / "tests").glob("*.py"))
                       + list((PACKAGE.parent / "scripts").glob("*.py"))):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        offenders += [f"{path.name}:{line} {name}" for line, name in _private_uses(tree)]
    assert not offenders, offenders


def test_the_private_helper_check_finds_each_form():
    code = """
from railss import report_html as r, variants
from railss.stability import _hidden
import railss.model as m
railss.stability._x
r._save
m._cache
monkeypatch.setattr(variants, "_pool", None)
railss._files.write_bytes
"""
    names = [name for _, name in _private_uses(ast.parse(code))]
    assert names == ["railss.stability._hidden", "railss.stability._x",
                     "railss.report_html._save", "railss.model._cache",
                     "railss.variants._pool"], names


@pytest.mark.parametrize("expression, module, name", [
    ("railss.profile_names", "railss.contact", "profile_names"),
    ("railss.PARAMETER_GROUPS", "railss.vehicle", "PARAMETER_GROUPS"),
    ("railss.seed_time_plot", "railss.response_plot", "seed_time_plot"),
    ("railss.contact.critical_speed_amplitude", "railss.stability", "critical_speed_amplitude"),
    ("railss.vehicle.load_vehicle", "railss.vehicle_file", "load_vehicle")])
def test_a_name_that_left_the_api_table_says_where_it_went(expression, module, name):
    namespace = {"railss": importlib.import_module("railss")}
    with pytest.raises(AttributeError, match=re.escape(module)):
        eval(expression, namespace)
    assert hasattr(importlib.import_module(module), name)
