"""Contextual GP, context nearest xy, evolved automatically.

Context points move, and new genes grow by specialization.

Stack set, staged fitness. Run as `python experiments/cgp_auto_xy.py` or distributed as
`python -m scoop experiments/cgp_auto_xy.py`; `--resume OUT/checkpoint.json` continues a run.
"""

import sys

from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(
        set_name="stack",
        description=__doc__,
        context="nearest xy",
        evolve_contexts=True,
    )
    if status:  # a plain exit: SCOOP reports SystemExit(0) as an error
        sys.exit(status)
