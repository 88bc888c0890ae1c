"""Contextual GP's warm start: the genes evolve tied together, then go their own ways.

A contextual run of ``warm_share > 0`` first evolves its genes as one program
(:func:`.cgp.tied_toolbox`: every gene the same tree), for that share of its
budget, so that each gene starts from a soldier that already fights; then the
genes untie and the contextual operators take over. The plan is made once and
kept in the run's state (``state.extra["warm"]``), so a resumed run keeps it.
"""

import time

from soldier_deap.evolution.algorithms import eaSoldier
from soldier_deap.evolution.cgp import tied_toolbox


def warm_phase(state, toolbox, generations, minutes, deadline, on_untie, **options):
    """Evolve a contextual run's warm start while it lasts; return whether the genes are untied.

    The generations run with :func:`.cgp.tied_toolbox` until the plan of
    :func:`warm_start` is spent, then ``state.extra["untied_at"]`` is set and
    ``on_untie(state)`` called. ``False``: the run's own budget ended first.
    ``generations`` and ``minutes`` are the run's whole budget (``--generations``,
    ``--minutes``, ``None`` for no time limit), ``deadline`` its
    ``time.monotonic()`` end in this session (or ``None``); ``options`` go to
    :func:`.algorithms.eaSoldier`.
    """
    if not warm_start(state, toolbox.config, generations, minutes, deadline):
        return True
    warm, limit, warm_deadline = state.extra["warm"], generations, deadline
    if "seconds" in warm:
        ends = time.monotonic() + warm["seconds"] - state.elapsed
        warm_deadline = ends if deadline is None else min(deadline, ends)
    else:
        limit = min(limit, warm["generations"])
    eaSoldier(state, tied_toolbox(toolbox), limit, deadline=warm_deadline, **options)
    # eaSoldier returns early only when its own budget (or the run's) is spent
    if state.generation >= generations or (deadline is not None and time.monotonic() >= deadline):
        return False
    state.extra["untied_at"] = state.generation
    on_untie(state)
    return True


def warm_start(state, config, generations, minutes, deadline):
    """Whether a contextual run is (still) in its warm start; plans it on first call.

    The plan, kept in ``state.extra["warm"]``, is ``{"seconds": S}``
    (``warm_share`` of the run's ``--minutes``, its whole budget in every
    session) or ``{"generations": G}``
    (``warm_share`` of ``--generations``, the run's total in every session).
    ``state.extra["untied_at"]`` is the generation the genes untied at.
    """
    if "untied_at" in state.extra:
        return False
    warm = state.extra.get("warm")
    if warm is None and (config.warm_share <= 0 or state.generation > 0):
        state.extra["untied_at"] = state.generation  # no warm start (or a run from before it)
        return False
    if deadline is not None and warm is None:
        state.extra["warm"] = {"seconds": config.warm_share * 60 * minutes}
    elif warm is None or "generations" in warm:
        # --generations is the run's total, the same in every session
        state.extra["warm"] = {"generations": round(config.warm_share * generations)}
    if warm_over(state):
        state.extra["untied_at"] = state.generation
        return False
    return True


def warm_over(state):
    """Whether the warm start planned in ``state.extra["warm"]`` is spent."""
    warm = state.extra["warm"]
    if "seconds" in warm:
        return state.elapsed >= warm["seconds"]
    return state.generation >= warm["generations"]
