import importlib
import subprocess
import sys

import pytest

import soldier_deap


def test_every_exported_name_resolves_to_its_module_object():
    for name, module in soldier_deap._EXPORTS.items():
        assert getattr(soldier_deap, name) is getattr(importlib.import_module(module), name)


def test_importing_the_package_does_not_load_numba():
    code = "import sys, soldier_deap; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_thing"):
        soldier_deap.no_such_thing  # noqa: B018
