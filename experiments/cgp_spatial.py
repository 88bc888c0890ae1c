"""Contextual GP, context rooms, defined by hand and held fixed.

Between generations the best individuals' genes are refined one at a time.

Stack set, staged fitness. Run as `python experiments/cgp_spatial.py` or distributed as
`python -m scoop experiments/cgp_spatial.py`; `--resume OUT/checkpoint.json` continues a run.
"""

from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import main

if __name__ == "__main__":
    status = main(technique="cgp-rooms", description=__doc__)
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(status)
