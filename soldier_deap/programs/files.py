"""Behaviour files: a program, or the genes of a contextual individual (RULES section 10).

A single program (``docs/programs.md``)::

    # any comment line starts with '#'
    # set: stack            <- optional: the primitive set (plain, stack, typed)
    RETURN(...)             <- the program, one line

A contextual individual: a ``# context:`` line, then one ``gene`` line per
gene, ``gene CONTEXT: PROGRAM``, where CONTEXT is the point's coordinates
(``nearest xy`` / ``nearest generic``), a room letter or ``.`` (``rooms``), or
a stage name (``stages``), in the order the selector numbers them::

    # set: stack
    # context: nearest xy
    gene 4 6: RETURN(...)
    gene 15 12: RETURN(...)

Blank lines are ignored. Without a ``set:`` line, the set is the first of
``stack`` (which holds every plain program) and ``typed`` that accepts every
program line. Loading never evaluates the text as Python.
"""

import os
import re
from dataclasses import dataclass
from importlib import resources

from soldier_deap import contexts
from soldier_deap.atomic import InputFileError, read_input, write_text
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.programs import sets
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program
from soldier_deap.rules import DEFAULT_RULES

# a set or context line may end in a comment of its own: "# set: typed  # why"
_SET_LINE = re.compile(r"#\s*set\s*:\s*([^\s#]+)\s*(?:#.*)?$")
_SET_START = re.compile(r"#\s*set\s*:")
_CONTEXT_LINE = re.compile(r"#\s*context\s*:\s*([^#]*?)\s*(?:#.*)?$")
_GENE_LINE = re.compile(r"\s*gene\s+([^:]*):(.*)$")


@dataclass
class Behaviour:
    """A loaded behaviour: the primitive set's name, its trees, and where it came from.

    ``context`` is ``None`` for a single program, else the :class:`ContextSpec`
    of the genes, whose points (``nearest``) or labels are in ``contexts_``.
    """

    set_name: str
    trees: list
    source: str
    comments: list
    context: ContextSpec | None = None
    contexts_: list | None = None

    @property
    def tree(self):
        """The single program of a one-gene behaviour."""
        return self.trees[0]

    @property
    def genes(self):
        """The genes (``Gene`` objects) of a contextual behaviour."""
        points = self.contexts_ if self.context and self.context.has_points else None
        return [Gene(points[i] if points else None, t) for i, t in enumerate(self.trees)]

    def pset(self, rules=DEFAULT_RULES):
        """Return the (shared) primitive set of this behaviour."""
        return sets.get_pset(self.set_name, rules)

    def for_arena(self, arena, rules=DEFAULT_RULES):
        """Return ``(trees, selector)`` to play this behaviour on ``arena``.

        A single program has selector ``None``. The genes of rooms and stages
        are put in the selector's order (room letters sorted, then ``.``; the
        stages of :data:`soldier_deap.contexts.STAGES`); a file whose labels
        are not exactly those of the map is refused.
        """
        if self.context is None:
            return self.trees, None
        trees, genes = self.trees, self.genes
        if not self.context.has_points:
            expected = list(self.context.labels(arena))
            if sorted(self.contexts_) != sorted(expected) or len(set(self.contexts_)) != len(
                self.contexts_
            ):
                raise BehaviourFileError(
                    f"{self.source}: genes for {' '.join(self.contexts_)}, but map "
                    f"{arena.map.name!r} needs one gene each for {' '.join(expected)}"
                )
            order = [self.contexts_.index(label) for label in expected]
            trees = [self.trees[i] for i in order]
            genes = [genes[i] for i in order]
        try:
            return trees, self.context.selector(genes, arena, rules)
        except ValueError as error:
            raise BehaviourFileError(f"{self.source}: {error}") from None


class BehaviourFileError(ValueError):
    """A behaviour file that cannot be loaded; the message names the file and line."""


def parse_behaviour(text, source="<behaviour>", set_name=None, rules=DEFAULT_RULES):
    """Parse the text of a behaviour file and return a :class:`Behaviour`.

    Raises :class:`BehaviourFileError` or :class:`ProgramSyntaxError` naming
    ``source`` and the line.
    """
    comments, programs, context, labels = [], [], None, []
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark, as editors on Windows write
    # Lines end at LF (or CRLF) only: str.splitlines() would also split at a vertical
    # tab, NEL or U+2028, so the line numbers in messages would not be the editor's.
    for number, line in enumerate(text.split("\n"), 1):
        line = line.removesuffix("\r")
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            match = _SET_LINE.match(stripped)
            context_match = _CONTEXT_LINE.match(stripped)
            if match:
                set_name = _set_line(match.group(1), set_name, source, number)
            elif context_match:
                try:
                    context = ContextSpec.from_text(context_match.group(1))
                except ValueError as error:
                    raise BehaviourFileError(f"{source}:{number}: {error}") from None
            elif _SET_START.match(stripped):
                raise BehaviourFileError(
                    f"{source}:{number}: a set line is '# set: NAME' (plain, stack or typed),"
                    f" found {stripped!r}"
                )
            else:
                comments.append(stripped[1:].strip())
            continue
        gene = _GENE_LINE.match(line)
        if gene:
            labels.append((number, gene.group(1).strip()))
            programs.append((number, gene.group(2), gene.start(2)))
        else:
            programs.append((number, line, 0))
    if not programs:
        raise BehaviourFileError(f"{source}: no program line in the file")
    if context is None:
        if labels:
            raise BehaviourFileError(
                f"{source}:{labels[0][0]}: a gene line needs a '# context:' line"
            )
        if len(programs) > 1:
            raise BehaviourFileError(
                f"{source}:{programs[1][0]}: a second program line; "
                "a behaviour file holds one program, or gene lines with a '# context:' line"
            )
    elif len(labels) != len(programs):
        unlabeled = next(n for n, _, _ in programs if n not in {m for m, _ in labels})
        raise BehaviourFileError(f"{source}:{unlabeled}: expected 'gene CONTEXT: PROGRAM'")
    # every registered set in order, but plain (its programs are also stack programs)
    candidates = [set_name] if set_name else [s for s in sets.PRIMITIVE_SETS if s != "plain"]
    first_error = None
    for name in candidates:
        try:
            trees = [
                _parse_line(line, n, shift, name, rules, source) for n, line, shift in programs
            ]
        except ProgramSyntaxError as error:
            first_error = first_error or error
            continue
        points = _contexts(context, labels, source, rules) if context else None
        return Behaviour(name, trees, source, comments, context, points)
    raise first_error


def _parse_line(line, number, shift, set_name, rules, source):
    try:
        return parse_program(line, sets.get_pset(set_name, rules))
    except ProgramSyntaxError as error:
        raise error.located(source, number, shift) from None


def _set_line(value, set_name, source, number):
    if set_name is not None and set_name != value:
        raise BehaviourFileError(
            f"{source}:{number}: file says set {value!r}, but set {set_name!r} was asked for"
        )
    if value not in sets.PRIMITIVE_SETS:
        known = ", ".join(sorted(sets.PRIMITIVE_SETS))
        raise BehaviourFileError(
            f"{source}:{number}: unknown primitive set {value!r} (known: {known})"
        )
    return value


def _contexts(context, labels, source, rules):
    if not context.has_points:
        known = contexts.STAGES if context.kind == "stages" else None
        for number, label in labels:
            if known is not None and label not in known:
                raise BehaviourFileError(
                    f"{source}:{number}: unknown stage {label!r} (stages: {', '.join(known)})"
                )
            if known is None and not (label == "." or (len(label) == 1 and label.isupper())):
                raise BehaviourFileError(
                    f"{source}:{number}: {label!r} is not a room letter or '.'"
                )
        return [label for _, label in labels]
    size = len(context.dimensions())
    points = []
    for number, label in labels:
        words = label.split()
        try:
            point = [float(w) for w in words]
        except ValueError:
            raise BehaviourFileError(
                f"{source}:{number}: a context point is {size} numbers, found {label!r}"
            ) from None
        if len(point) != size or not all(map(_finite, point)):
            raise BehaviourFileError(
                f"{source}:{number}: a {context.space} context point is {size} finite numbers,"
                f" found {label!r}"
            )
        points.append(point)
    return points


def _finite(value):
    return value == value and value not in (float("inf"), float("-inf"))


def load_behaviour(path, set_name=None, rules=DEFAULT_RULES):
    """Load a behaviour file (a path, or the name of a shipped example) and return it."""
    path = os.fspath(path)
    if not os.path.exists(path) and path in example_names():
        text = resources.files("soldier_deap.examples").joinpath(f"{path}.txt").read_text()
        return parse_behaviour(text, f"example:{path}", set_name, rules)
    try:
        text = read_input(path, "behaviour file").decode("utf-8")
    except FileNotFoundError:
        examples = ", ".join(example_names())
        raise FileNotFoundError(
            f"no behaviour file {path!r} (shipped examples by name: {examples})"
        ) from None
    except InputFileError as error:
        raise BehaviourFileError(str(error)) from None
    except UnicodeDecodeError as error:
        raise BehaviourFileError(f"{path}: not a UTF-8 text file ({error})") from None
    return parse_behaviour(text, path, set_name, rules)


def format_behaviour(tree, set_name, comments=()):
    """Return the text of a behaviour file holding ``tree`` of set ``set_name``."""
    lines = [f"# {c}" for c in comments]
    lines.append(f"# set: {set_name}")
    lines.append(str(tree))
    return "\n".join(lines) + "\n"


def format_genes(genes, set_name, context, labels=None, comments=()):
    """Return the text of a behaviour file of a contextual individual.

    ``genes`` are :class:`Gene` objects; ``labels`` (rooms and stages) name
    each gene's room letter or stage, in order.
    """
    lines = [f"# {c}" for c in comments]
    lines += [f"# set: {set_name}", f"# context: {context.to_text()}"]
    for i, gene in enumerate(genes):
        where = " ".join(repr(float(v)) for v in gene.point) if context.has_points else labels[i]
        lines.append(f"gene {where}: {gene.tree}")
    return "\n".join(lines) + "\n"


def behaviour_text(behaviour, comments=True):
    """The behaviour-file text of a loaded :class:`Behaviour`: one program, or its genes.

    ``comments=False`` leaves its comment lines out. Loading the text gives the
    same behaviour back.
    """
    kept = behaviour.comments if comments else ()
    if behaviour.context is None:
        return format_behaviour(behaviour.tree, behaviour.set_name, kept)
    labels = None if behaviour.context.has_points else behaviour.contexts_
    return format_genes(behaviour.genes, behaviour.set_name, behaviour.context, labels, kept)


def save_behaviour(path, tree, set_name, comments=(), text=None):
    """Write a behaviour file atomically (temporary file, then rename).

    ``text`` (e.g. from :func:`format_genes`) replaces the single-program text.
    """
    write_text(path, text if text is not None else format_behaviour(tree, set_name, comments))


def example_names():
    """Return the sorted names of the example behaviours shipped with the package."""
    files = resources.files("soldier_deap.examples").iterdir()
    return sorted(f.name[:-4] for f in files if f.name.endswith(".txt"))
