"""Stack GP: the stack primitive set (the paper's results section).

Search settings come from ``--preset`` (default ``strong``, the study's best;
``--preset paper`` for the paper's).

Run as `python experiments/stack_gp.py` or distributed as `python -m scoop experiments/stack_gp.py`.
"""

import sys

from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(set_name="stack", description=__doc__)
    if status:  # a plain exit: SCOOP reports SystemExit(0) as an error
        sys.exit(status)
