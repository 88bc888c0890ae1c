"""A run's champion tested on other maps: the ``generalization.json`` of a run folder.

Both studies (``experiments/paper_tables.py`` and ``experiments/quality.py``)
test each champion, once trained, on the shipped maps. The file is written
after every map, so a stopped study keeps the maps already tested; it is
started again when the battles or the test seed change.
"""

import os
import time

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.atomic import write_json
from soldier_deap.programs.files import BehaviourFileError, load_behaviour
from soldier_deap.reproduce.techniques import read_json
from soldier_deap.review.testing import test_behaviour

FILE = "generalization.json"
"""The name of the file, in a run's folder."""


def test_on_maps(folder, maps, battles, test_seed, on_map=None):
    """Test ``folder/best.txt`` on every map of ``maps`` not yet in ``folder/generalization.json``.

    A map whose rooms the champion cannot play (a contextual soldier's genes
    are tied to its training map's rooms) is recorded as not applicable, with
    the reason. ``on_map(name, entry)`` is called after each map.

    Args:
        folder: A run's folder, with its ``best.txt``.
        maps: Map names (of :func:`soldier_deap.arena.get_arena`).
        battles: Test battles a map.
        test_seed: The test battles' seed.
        on_map: Called as ``on_map(name, entry)`` after each map, or ``None``.

    Returns:
        ``(data, tested)``: the file's content, ``{"test_seed", "battles",
        "maps": {name: {"applicable", "test" | "reason", "seconds"}}}``, and
        the names of the maps tested by this call.
    """
    path = os.path.join(folder, FILE)
    data = read_json(path) or {}
    if (data.get("test_seed"), data.get("battles")) != (test_seed, battles):
        data = {"test_seed": test_seed, "battles": battles, "maps": {}}
    todo = [name for name in maps if name not in data["maps"]]
    if not todo:
        return data, []
    best = os.path.join(folder, "best.txt")
    behaviour = load_behaviour(best)
    for name in todo:
        started = time.monotonic()
        try:
            tally = test_behaviour(behaviour, get_arena(name), battles, test_seed, bar=False)
            entry = {"applicable": True, "test": scores.summary(tally)}
        except BehaviourFileError as error:
            reason = str(error).removeprefix(f"{best}: ")
            entry = {"applicable": False, "reason": f"not applicable: {reason}"}
        entry["seconds"] = time.monotonic() - started
        data["maps"][name] = entry
        write_json(path, data)
        if on_map is not None:
            on_map(name, entry)
    return data, todo
