r"""ASCII replays: the steps of a battle log as text frames, and a playback that prints them.

A frame is the 21 lines of the map (``#`` wall, ``.`` floor), the good soldier
``G`` and the bad soldier ``B`` on their cells, each with an arrow for its
facing on the cell ahead of it (``^ / > \ v / < \`` for N, NE, E, SE, S, SW,
W, NW; drawn only on a floor cell, and not for a dead soldier), then status
lines: the step, each soldier's cell, facing, health and whether it sees the
other, this step's actions, shots and hits, and at the last step the outcome.
"""

import sys
import time

from soldier_deap import codes
from soldier_deap.review.replay import log_map

ARROWS = ("", "^", "/", ">", "\\", "v", "/", "<", "\\")
"""The facing arrow of each direction 1..8 (index 0 unused)."""

_HEALTH = ("healthy", "injured", "dead")


def _describe(event, key, letter, other):
    x, y, facing, health = event[key]
    sees = f", sees {other}" if event.get(f"{key}_sees") and health < codes.DEAD else ""
    return f"{letter} ({x},{y}) {codes.DIRECTION_NAMES[facing]} {_HEALTH[health]}{sees}"


def ascii_frame(events, k, game_map=None):
    """Return step ``k`` of a battle log as text.

    Args:
        events: The log, ``list[dict]`` (see :mod:`.battle_log`).
        k: The step, an index into ``events`` (0 is the start).
        game_map: The :class:`~soldier_deap.arena.Map` (default: the log's own).

    Returns:
        ``str``: 21 map lines of 21 characters (row ``y`` is line ``y``, column
        ``x`` is character ``x``), then two or three status lines; no final newline.
    """
    game_map = game_map or log_map(events)
    event, last = events[k], events[-1]
    rows = [["#" if v == codes.WALL else "." for v in row] for row in game_map.grid]
    for key in ("good", "bad"):
        x, y, facing, health = event[key]
        ax, ay = x + codes.DX[facing], y + codes.DY[facing]
        if rows[ay][ax] == "." and health < codes.DEAD:
            rows[ay][ax] = ARROWS[facing]
    for key, letter in (("good", "G"), ("bad", "B")):
        x, y = event[key][:2]
        rows[y][x] = letter
    lines = ["".join(row) for row in rows]
    lines.append(
        f"step {k}/{last['step']}  {_describe(event, 'good', 'G', 'B')}  "
        f"{_describe(event, 'bad', 'B', 'G')}"
    )
    if k == 0:
        lines.append("start")
    else:
        good = event["action"]
        if event["good_shot"]:
            aimed = event.get("good_aimed", True)
            good += " (hit)" if event["good_hit"] else " (miss)" if aimed else " (out of sight)"
        bad = (
            ("shoots (hit)" if event["bad_hit"] else "shoots (miss)") if event["bad_shot"] else "-"
        )
        genes = len(events[0].get("header", {}).get("genes", ()))
        lines.append(f"G: {good}  B: {bad}" + (f"  gene {event['gene']}" if genes > 1 else ""))
    if k == len(events) - 1 and "outcome" in event:
        outcome = event["outcome"]
        lines.append(
            f"{outcome['result'].upper()} at step {outcome['steps']}: hits given "
            f"{outcome['hits_given']}, taken {outcome['hits_taken']}"
        )
    return "\n".join(lines)


def play_ascii(events, game_map=None, delay=0.25, out=None):
    """Print every step of a battle log as an ASCII frame, ``delay`` seconds apart.

    Args:
        events: The log, ``list[dict]``.
        game_map: The :class:`~soldier_deap.arena.Map` (default: the log's own).
        delay: Seconds between frames (``0``: no waiting, as for tests).
        out: The text stream to print to (default ``sys.stdout``). On a terminal
            with a delay, the screen is cleared before each frame; otherwise
            frames are separated by a blank line.

    Returns:
        The number of frames printed (``len(events)``).
    """
    out = out if out is not None else sys.stdout
    game_map = game_map or log_map(events)
    clear = delay > 0 and hasattr(out, "isatty") and out.isatty()
    for k in range(len(events)):
        if k and delay > 0:
            time.sleep(delay)
        prefix = "\x1b[H\x1b[2J" if clear else ("\n" if k else "")
        out.write(prefix + ascii_frame(events, k, game_map) + "\n")
        out.flush()
    return len(events)
