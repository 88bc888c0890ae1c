"""How far an evolved program is from a better one: test it and its hand-made edits.

    python experiments/edits.py champion_typed --battles 100000

tests a typed-set or stack-set behaviour and, on the same test battles, each
walk-up edit of its set (``soldier_deap.review.edits.EDITS_BY_SET``: every
``SHOOT`` replaced by a walk-up subtree, or by one part of it), prints a Markdown table and, with
``--json FILE``, writes the rows; ``--save DIR`` writes each edited program as a
behaviour file (``DIR/edit-K.txt``, K its row: ``soldier-deap show DIR/edit-1.txt
--engagements 2000`` tells how its fights begin). ``docs/quality.md`` quotes its table.
"""

import argparse
import os
import sys

from soldier_deap.arena import DEFAULT_MAP, get_arena
from soldier_deap.argtypes import non_negative_int, positive_int
from soldier_deap.atomic import write_json, write_text
from soldier_deap.programs.files import format_behaviour, load_behaviour
from soldier_deap.review.edits import edit_table, format_edit_table


def main(argv=None):
    """Run the edit table of ``argv``'s behaviour; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "behaviour", help="a typed-set or stack-set behaviour file, or a shipped example name"
    )
    parser.add_argument(
        "--battles", type=positive_int, default=100_000, help="test battles each (default 100000)"
    )
    parser.add_argument("--seed", type=non_negative_int, default=0, help="test seed (default 0)")
    parser.add_argument("--map", default=DEFAULT_MAP, help=f"map (default {DEFAULT_MAP})")
    parser.add_argument(
        "--json", default=None, metavar="FILE", help="also write the rows here (default: none)"
    )
    parser.add_argument(
        "--save",
        default=None,
        metavar="DIR",
        help="also write each edited program to DIR/edit-K.txt, K its row (default: none)",
    )
    args = parser.parse_args(argv)
    behaviour = load_behaviour(args.behaviour)
    try:  # the edits are those of the behaviour's set; edit_table names the sets that have some
        rows = edit_table(behaviour, get_arena(args.map), args.battles, args.seed)
    except ValueError as error:
        parser.error(str(error))
    print(f"{args.behaviour} on {args.map}, {args.battles} test battles each (seed {args.seed})")
    print(format_edit_table(rows), end="")
    if args.json:
        write_json(args.json, {"behaviour": args.behaviour, "map": args.map, "rows": rows})
    if args.save:
        os.makedirs(args.save, exist_ok=True)
        for k, row in enumerate(rows):
            comments = (f"{args.behaviour}, edit: {row['label']}",)
            text = format_behaviour(row["program"], behaviour.set_name, comments)
            write_text(os.path.join(args.save, f"edit-{k}.txt"), text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
