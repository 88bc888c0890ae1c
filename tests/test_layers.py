"""The package's layers, as the README's tour states them: no import runs up a layer."""

import ast
import os

import pytest

PACKAGE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "soldier_deap")

# lowest first; a module may import its own layer and those below
LAYERS = [
    {"__version__", "codes", "rules", "rng", "atomic", "argtypes", "contexts", "genes",
     "records", "cases", "scores", "arena"},
    {"programs", "examples"},
    {"engine"},
    {"review", "envs"},
    {"evolution", "errors"},  # errors: how a run and a command report (it asks parallel)
    {"reproduce", "cli"},
]  # fmt: skip
EXCEPTIONS = set()  # (module, part) pairs allowed to import up a layer: none now


def layer_of(part):
    for level, names in enumerate(LAYERS):
        if part in names:
            return level
    raise AssertionError(f"soldier_deap.{part} is in no layer of {__file__}")


def _absolute(node, path):
    # the module an ``ImportFrom`` names, relative ones (``from . import x``) resolved
    if node.level == 0:
        return node.module
    package = os.path.relpath(os.path.dirname(path), os.path.dirname(PACKAGE)).split(os.sep)
    base = package[: len(package) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(path):
    """The top-level parts of ``soldier_deap`` a module imports (at any depth in it)."""
    tree = ast.parse(open(path, encoding="utf-8").read(), path)
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or node.level):
            module = _absolute(node, path)
            if module == "soldier_deap":
                found.update(alias.name for alias in node.names)
            elif module.startswith("soldier_deap."):
                found.add(module.split(".")[1])
        elif isinstance(node, ast.Import):
            found.update(
                a.name.split(".")[1] for a in node.names if a.name.startswith("soldier_deap.")
            )
    return found


def modules():
    for folder, _, files in os.walk(PACKAGE):
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                yield os.path.relpath(path, PACKAGE).replace(os.sep, "/")


@pytest.mark.parametrize("module", sorted(modules()))
def test_no_module_imports_a_higher_layer(module):
    own = module.split("/")[0].removesuffix(".py")
    if own == "__init__":
        return  # the package's own __init__ re-exports the layers' public names
    level = layer_of(own)
    upward = sorted(
        part
        for part in imports(os.path.join(PACKAGE, module))
        if layer_of(part) > level and (module, part) not in EXCEPTIONS
    )
    assert not upward, f"soldier_deap/{module} (layer {level}) imports {upward}"


def test_the_rule_catches_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from soldier_deap.engine.play import tally\n")
    assert imports(bad) == {"engine"} and layer_of("engine") > layer_of("programs")


def test_relative_imports_are_resolved_against_the_module_s_package():
    # scores.py and arena/maps.py import with dots: the check must see those parts too
    assert {"records", "rules"} <= imports(os.path.join(PACKAGE, "scores.py"))
    assert {"atomic", "codes"} <= imports(os.path.join(PACKAGE, "arena", "maps.py"))
