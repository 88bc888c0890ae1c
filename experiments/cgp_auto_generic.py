"""Contextual GP, context nearest generic, evolved automatically.

Context points move, and new genes grow by specialization.

Stack set, staged fitness. Run as `python experiments/cgp_auto_generic.py` or distributed as
`python -m scoop experiments/cgp_auto_generic.py`; `--resume OUT/checkpoint.json` continues a run.
"""

from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(technique="cgp-auto-generic", description=__doc__)
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(status)
