"""Named sets of run settings: the paper's, and the project's default.

A preset is a dict of ``argparse`` destinations (as :func:`.options.add_run_arguments`
names them) to values; :func:`apply_preset` makes them the parser's defaults,
so an option given on the command line still wins over its preset.

- ``paper``: the settings as the paper writes them and ``RULES.md`` pins them:
  tournaments of two on the staged fitness, 120 battles an evaluation, no
  islands, no retest; contextual specialization from random trees; the champion
  chosen by fitness among the hall of fame.
- ``strong`` (the default): what issue 13's study found best (``docs/quality.md``):
  the ``staged-wins`` fitness, lexicase selection over the generation's battles,
  a population of 1,000; for the strongly typed sets and the stack sets with
  SNEAK_UP (:data:`SET_PRESETS`) also the ``approach`` cases and the range
  curriculum, which lift their soldiers off the plateau where they shoot on sight,
  and which the stack set's own soldiers cannot use (they cannot walk up); the
  champion chosen by success among the hall of fame and the last population
  (:mod:`.champion`); and for stack GP's script, unless ``--set`` says otherwise,
  the ``stack-stealth`` set (:data:`PRESET_SETS`).
"""

PRESETS = {
    "paper": {
        "population": 2000,
        "fitness": "staged",
        "selection": "tournament",
        "cases": "staged",
        "lexicase_ties": "random",
        "tournament": 2,
        "battles": 120,
        "islands": 1,
        "retest": 0,
        "mutation": "subtree",
        "polish": 0,
        "curriculum": 0,
        "specialize_start": "random",
        "champion": "hall-of-fame",
        "champion_by": "fitness",
        "validation_battles": 5000,
    },
    "strong": {
        "population": 1000,
        "fitness": "staged-wins",
        "selection": "lexicase",
        "cases": "staged",
        "lexicase_ties": "random",
        "tournament": 2,
        "battles": 120,
        "islands": 1,
        "retest": 0,
        "mutation": "subtree",
        "polish": 0,
        "curriculum": 0,
        "specialize_start": "mutants",
        "champion": "population",
        "champion_by": "success",
        "validation_battles": 20000,
    },
}
"""Preset name -> settings (``argparse`` destinations -> values)."""

_WALK_UP = {"cases": "approach", "curriculum": 300, "curriculum_floor": 0.0}
_WALKERS = ("typed", "typed-sneak", "typed-stealth", "stack-sneak", "stack-stalk", "stack-stealth")
SET_PRESETS = {("strong", name): _WALK_UP for name in _WALKERS}
"""(preset, set) -> the settings that preset changes for that primitive set (the typed
sets and the stack sets with SNEAK_UP all walk up under ``strong``; for ``stack-sneak`` the
settings gave 71.1% where the strong preset's own gave 64.5%, seed 801, ``docs/quality.md``,
session 19)."""

PRESET_SETS = {("strong", "stack"): "stack-stealth"}
"""(preset, a script's default set) -> the primitive set that preset runs in its place when
``--set`` is not given and the run has no contexts: stack GP's script runs ``stack-stealth``
(the stack set with SNEAK_UP, DISTANCE_TO_ENEMY and IF_I_CAN_SNEAK_UP) under ``strong``,
the stack set under ``paper`` (``docs/quality.md``, sessions 19 to 21; ``stack-stalk``,
without IF_I_CAN_SNEAK_UP, in session 20). Contextual GP keeps its set."""

DEFAULT_PRESET = "strong"
"""The preset of ``soldier-deap evolve`` and ``experiments/*.py`` unless told otherwise."""


def set_of(name, set_name, context=None):
    """The primitive set preset ``name`` runs for a script whose default is ``set_name``.

    ``context`` is the run's context kind (``None``: no contexts, the only runs a
    preset gives another set, :data:`PRESET_SETS`).
    """
    if context is not None:
        return set_name
    return PRESET_SETS.get((name, set_name), set_name)


def settings_of(name, set_name="stack"):
    """Preset ``name``'s settings for primitive set ``set_name`` (a new dict).

    Raises:
        ValueError: For an unknown preset.
    """
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    return {**PRESETS[name], **SET_PRESETS.get((name, set_name), {})}


def apply_preset(parser, name, overrides=None, set_name="stack"):
    """Make preset ``name``'s settings for ``set_name`` (then ``overrides``) the defaults."""
    parser.set_defaults(**settings_of(name, set_name), **(overrides or {}))
    return parser
