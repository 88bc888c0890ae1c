"""soldier-deap: evolving close-combat soldier behaviours with DEAP.

The public API, re-exported by name; each is imported on first use, so that
``import soldier_deap`` stays light (numba loads with the fast engine only):

>>> from soldier_deap import get_arena, load_behaviour, tally
"""

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "Rules": "soldier_deap.rules",
    "DEFAULT_RULES": "soldier_deap.rules",
    "get_arena": "soldier_deap.arena",
    "load_map": "soldier_deap.arena",
    "parse_map": "soldier_deap.arena",
    "shipped_maps": "soldier_deap.arena",
    "make_pset": "soldier_deap.programs.sets",
    "get_pset": "soldier_deap.programs.sets",
    "gen_program": "soldier_deap.programs.sets",
    "PRIMITIVE_SETS": "soldier_deap.programs.sets",
    "parse_program": "soldier_deap.programs.parse",
    "load_behaviour": "soldier_deap.programs.files",
    "save_behaviour": "soldier_deap.programs.files",
    "play": "soldier_deap.engine.play",
    "tally": "soldier_deap.engine.play",
    "play_many": "soldier_deap.engine.play",
    "play_reference": "soldier_deap.engine.reference",
    "Outcomes": "soldier_deap.records",
    "BattleRecord": "soldier_deap.records",
    "Tally": "soldier_deap.scores",
    "FITNESSES": "soldier_deap.scores",
    "Gene": "soldier_deap.genes",
    "ContextSpec": "soldier_deap.genes",
    "GPConfig": "soldier_deap.evolution.toolbox",
    "make_toolbox": "soldier_deap.evolution.toolbox",
    "CGPConfig": "soldier_deap.evolution.cgp",
    "make_cgp_toolbox": "soldier_deap.evolution.cgp",
    "eaSoldier": "soldier_deap.evolution.algorithms",
    "new_state": "soldier_deap.evolution.algorithms",
    "Evaluator": "soldier_deap.evolution.evaluate",
    "EvalSpec": "soldier_deap.evolution.evaluate",
    "RunSettings": "soldier_deap.evolution.settings",
    "run": "soldier_deap.evolution.run",
    "RunResult": "soldier_deap.evolution.run",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'soldier_deap' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__():
    return sorted(list(globals()) + __all__)
