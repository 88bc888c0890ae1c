"""Stack GP: the stack primitive set (the paper's results section).

Search settings come from ``--preset`` (default ``strong``, the study's best;
``--preset paper`` for the paper's). Under ``strong``, unless ``--set`` says
otherwise, the run's set is ``stack-stealth``: the stack set with ``SNEAK_UP``,
``DISTANCE_TO_ENEMY`` and ``IF_I_CAN_SNEAK_UP``, so its soldiers can walk up, and
break off where they would walk into the enemy's sight (``docs/quality.md``, sessions
20-21); ``--set stack`` or ``--preset paper`` runs the paper's stack set.

Run as `python experiments/stack_gp.py` or distributed as `python -m scoop experiments/stack_gp.py`.
"""

from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(technique="stack", description=__doc__)
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(status)
