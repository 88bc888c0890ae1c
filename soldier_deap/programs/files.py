"""Behaviour files: one program per file, with optional comment lines (RULES section 10).

Format (``docs/formats.md``)::

    # any comment line starts with '#'
    # set: stack            <- optional: the primitive set (plain, stack, typed)
    RETURN(...)             <- the program, one line

Blank lines are ignored. Without a ``set:`` line, the set is the first of
``stack`` (which holds every plain program) and ``typed`` that accepts the
line. Loading never evaluates the text as Python.
"""

import os
import re
from dataclasses import dataclass
from importlib import resources

from soldier_deap.programs import sets
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program
from soldier_deap.rules import DEFAULT_RULES

_SET_LINE = re.compile(r"#\s*set\s*:\s*(\S+)\s*$")


@dataclass
class Behaviour:
    """A loaded behaviour: the primitive set's name, its trees, and where it came from."""

    set_name: str
    trees: list
    source: str
    comments: list

    @property
    def tree(self):
        """The single program of a one-gene behaviour."""
        return self.trees[0]

    def pset(self, rules=DEFAULT_RULES):
        """Return the (shared) primitive set of this behaviour."""
        return sets.get_pset(self.set_name, rules)


class BehaviourFileError(ValueError):
    """A behaviour file that cannot be loaded; the message names the file and line."""


def parse_behaviour(text, source="<behaviour>", set_name=None, rules=DEFAULT_RULES):
    """Parse the text of a behaviour file and return a :class:`Behaviour`.

    Raises :class:`BehaviourFileError` or :class:`ProgramSyntaxError` naming
    ``source`` and the line.
    """
    comments, programs = [], []
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _SET_LINE.match(stripped)
            if match:
                if set_name is not None and set_name != match.group(1):
                    raise BehaviourFileError(
                        f"{source}:{number}: file says set {match.group(1)!r}, "
                        f"but set {set_name!r} was asked for"
                    )
                set_name = match.group(1)
                if set_name not in sets.PRIMITIVE_SETS:
                    known = ", ".join(sorted(sets.PRIMITIVE_SETS))
                    raise BehaviourFileError(
                        f"{source}:{number}: unknown primitive set {set_name!r} (known: {known})"
                    )
            else:
                comments.append(stripped[1:].strip())
            continue
        programs.append((number, line))
    if not programs:
        raise BehaviourFileError(f"{source}: no program line in the file")
    if len(programs) > 1:
        raise BehaviourFileError(
            f"{source}:{programs[1][0]}: a second program line; a behaviour file holds one program"
        )
    number, line = programs[0]
    candidates = [set_name] if set_name else ["stack", "typed"]
    first_error = None
    for name in candidates:
        try:
            tree = parse_program(line, sets.get_pset(name, rules))
        except ProgramSyntaxError as error:
            first_error = first_error or error.located(source, number)
            continue
        return Behaviour(name, [tree], source, comments)
    raise first_error


def load_behaviour(path, set_name=None, rules=DEFAULT_RULES):
    """Load a behaviour file (a path, or the name of a shipped example) and return it."""
    path = os.fspath(path)
    if not os.path.exists(path) and path in example_names():
        text = resources.files("soldier_deap.examples").joinpath(f"{path}.txt").read_text()
        return parse_behaviour(text, f"example:{path}", set_name, rules)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except FileNotFoundError:
        examples = ", ".join(example_names())
        raise FileNotFoundError(
            f"no behaviour file {path!r} (shipped examples by name: {examples})"
        ) from None
    except UnicodeDecodeError as error:
        raise BehaviourFileError(f"{path}: not a UTF-8 text file ({error})") from None
    return parse_behaviour(text, path, set_name, rules)


def format_behaviour(tree, set_name, comments=()):
    """Return the text of a behaviour file holding ``tree`` of set ``set_name``."""
    lines = [f"# {c}" for c in comments]
    lines.append(f"# set: {set_name}")
    lines.append(str(tree))
    return "\n".join(lines) + "\n"


def save_behaviour(path, tree, set_name, comments=()):
    """Write a behaviour file atomically (temporary file, then rename)."""
    path = os.fspath(path)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as handle:
        handle.write(format_behaviour(tree, set_name, comments))
    os.replace(tmp, path)


def example_names():
    """Return the sorted names of the example behaviours shipped with the package."""
    files = resources.files("soldier_deap.examples").iterdir()
    return sorted(f.name[:-4] for f in files if f.name.endswith(".txt"))
