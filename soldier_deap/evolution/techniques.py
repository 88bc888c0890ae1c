"""The techniques of the paper, one table: what each runs, and what the paper reports.

Every experiment script (``experiments/stack_gp.py``, ``cgp_spatial.py``, ...)
is :func:`soldier_deap.evolution.run.main` with one technique's name (its
parser: :func:`soldier_deap.evolution.options.technique_parser`), and
``experiments/paper_tables.py`` builds each technique's settings from the same
entry (:func:`settings_for`), so a script and the study cannot disagree on a
technique's set or contexts.
"""

from typing import NamedTuple


class Technique(NamedTuple):
    """A technique of the paper: how to run it, and what the paper reports of it."""

    label: str
    script: str  # the experiment script with the same options
    set_name: str
    fitness: str
    context: str | None  # contextual GP's context kind, or None
    evolve_contexts: bool
    paper: tuple  # percent: perfect, success, found, killed (None: not reported)
    source: str  # where in the paper the numbers are


TECHNIQUES = {
    "plain-points": Technique(
        "Plain GP, points fitness", "base_gp.py (points phase)", "plain", "points", None, False,
        (30, 60, None, None), "GP section, text: about 60% won, about 30% perfect",
    ),
    "plain-staged": Technique(
        "Plain GP, staged fitness", "base_gp.py (staged phase)", "plain", "staged", None, False,
        (None, 65, None, None), "staged fitness section and Results: 65% success",
    ),
    "stack": Technique(
        "Stack GP", "stack_gp.py", "stack", "staged", None, False,
        (30, 74, 99, 19), "Results",
    ),
    "typed": Technique(
        "Typed GP", "typed_gp.py", "typed", "staged", None, False,
        (None, None, None, None), "no numbers (abstract: no significant improvement)",
    ),
    "cgp-rooms": Technique(
        "Contextual GP, manual spatial contexts (rooms)", "cgp_spatial.py", "stack", "staged",
        "rooms", False, (32, 78, 100, 30), "Results",
    ),
    "cgp-stages": Technique(
        "Contextual GP, manual stage contexts", "cgp_stages.py", "stack", "staged",
        "stages", False, (31, 70, 95, 32), "Results",
    ),
    "cgp-auto-xy": Technique(
        "Contextual GP, automatic spatial contexts (nearest xy)", "cgp_auto_xy.py", "stack",
        "staged", "nearest xy", True, (32, 74, 99, 32), "Results",
    ),
    "cgp-auto-generic": Technique(
        "Contextual GP, automatic generic contexts", "cgp_auto_generic.py", "stack",
        "staged", "nearest generic", True, (33, 73, 100, 34), "Results",
    ),
}  # fmt: skip
"""Technique name -> :class:`Technique`, in the paper's order."""


def get_technique(name):
    """The :class:`Technique` called ``name``; ``ValueError`` naming the known ones if none."""
    if name not in TECHNIQUES:
        raise ValueError(f"unknown technique {name!r}; known: {', '.join(TECHNIQUES)}")
    return TECHNIQUES[name]


def script_fitness(technique):
    """The fitness a technique's script defaults to: ``None`` (the preset's) for a staged one.

    The paper's staged techniques take their preset's fitness (the paper's
    ``staged``, or ``staged-wins``); plain GP's points phase keeps ``points``.
    """
    return None if technique.fitness == "staged" else technique.fitness


def script_settings(technique):
    """What a technique's script sets of :class:`~.settings.RunSettings`: set, fitness, contexts.

    The other settings are at their defaults (a technique without contexts
    leaves ``context`` at ``None``: plain GP).
    """
    from soldier_deap.evolution.settings import Unset  # the table itself stays light

    # Unset: as the script's --set default, the preset may run another set in its place
    fields = {"set_name": Unset(technique.set_name), "fitness": script_fitness(technique)}
    if technique.context is not None:
        fields.update(context=technique.context, evolve_contexts=technique.evolve_contexts)
    return fields


def settings_for(name, **overrides):
    """The :class:`~.settings.RunSettings` of technique ``name``'s script, with ``overrides``.

    ``settings_for("cgp-rooms", seed=3)`` is what ``experiments/cgp_spatial.py
    --seed 3`` runs.
    """
    technique = get_technique(name)
    from soldier_deap.evolution.settings import RunSettings  # the table itself stays light

    return RunSettings(**{**script_settings(technique), **overrides})
