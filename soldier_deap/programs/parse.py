"""Behaviour lines <-> DEAP ``PrimitiveTree`` (RULES section 10), without ``eval``.

A program is one line: its DEAP string. The parser reads it token by token and
builds the tree from the primitive set's own node objects, checking every
node's name, type, number of children and parameter range; nothing read is
ever passed to Python's ``eval`` (DEAP's ``PrimitiveTree.from_string`` would).
``str(tree)`` of a parsed tree gives back the canonical line.
"""

import math
import re

from deap import gp

from soldier_deap.programs import sets

_TOKEN = re.compile(
    r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<number>[+-]?[0-9.][0-9A-Za-z.+-]*)"
    r"|(?P<punct>[(),])"
    r"|(?P<bad>\S))"
)
_INTEGER = re.compile(r"[0-9]+")
MAX_DIGITS = 40
"""The most characters a number of a program may have: more is never a valid
parameter nor a useful constant (Python's own limit, 4300 digits, would give an
error naming neither the file nor the line)."""


def _shown(text, most=24):
    return text if len(text) <= most else f"{text[:most]}... ({len(text)} characters)"


_FLOAT = re.compile(r"[+-]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+(?=[eE]))(?:[eE][+-]?[0-9]+)?")


class ProgramSyntaxError(ValueError):
    """A behaviour line that is not a valid program; names the source, line and column."""

    def __init__(self, message, column, line=None, source=None):
        self.message = message
        self.column = column
        self.line = line
        self.source = source
        super().__init__(self._text())

    def _text(self):
        where = self.source or "<program>"
        if self.line is not None:
            where += f":{self.line}"
        return f"{where}:{self.column}: {self.message}"

    def located(self, source, line, shift=0):
        """Return a copy naming ``source`` and ``line``; ``shift`` columns precede the program."""
        return ProgramSyntaxError(self.message, self.column + shift, line, source)


def _tokens(text):
    tokens = []
    pos = 0
    text = text.rstrip("\r\n")
    while pos < len(text):
        match = _TOKEN.match(text, pos)
        if match is None:  # only trailing spaces are left
            break
        column = match.start(match.lastgroup) + 1
        kind = match.lastgroup
        value = match.group(kind)
        tokens.append((kind, value, column))
        pos = match.end()
    return tokens


class _Parser:
    def __init__(self, text, pset):
        self.tokens = _tokens(text)
        self.pos = 0
        self.pset = pset
        self.nodes = []
        self.end_column = len(text.rstrip("\r\n")) + 1

    def peek(self):
        if self.pos < len(self.tokens):
            return self.tokens[self.pos]
        return ("end", "end of line", self.end_column)

    def take(self):
        token = self.peek()
        self.pos += 1
        if token[0] == "bad":
            raise ProgramSyntaxError(f"unexpected character {token[1]!r}", token[2])
        return token

    def expect(self, punct, context):
        kind, value, column = self.take()
        if kind != "punct" or value != punct:
            raise ProgramSyntaxError(f"expected {punct!r} {context}, found {value!r}", column)

    def tree(self, limits):
        """Parse a whole program; iterative, so a deep line cannot exhaust Python's stack."""
        frames = []  # [name, argument types, index of the child being read]
        expected = sets.Program
        while True:
            opened = self.one_node(expected, frames)
            if limits is not None:
                if len(self.nodes) > limits.max_nodes:
                    raise ProgramSyntaxError(
                        f"program has more than the limit of {limits.max_nodes} nodes",
                        self.peek()[2],
                    )
                if len(frames) > limits.max_height:
                    raise ProgramSyntaxError(
                        f"program is higher than the limit of {limits.max_height}",
                        self.peek()[2],
                    )
            if opened:
                expected = frames[-1][1][0]
                continue
            while frames:
                frame = frames[-1]
                name, args = frame[0], frame[1]
                frame[2] += 1
                kind, value, column = self.peek()
                if frame[2] < len(args):
                    if (kind, value) == ("punct", ")") or kind == "end":
                        raise ProgramSyntaxError(
                            f"node {name!r} needs {len(args)} children, found {frame[2]}", column
                        )
                    self.expect(",", f"between the children of {name}")
                    expected = args[frame[2]]
                    break
                if (kind, value) == ("punct", ","):
                    raise ProgramSyntaxError(
                        f"node {name!r} needs {len(args)} children, found more", column
                    )
                self.expect(")", f"to close {name}")
                frames.pop()
            else:
                return

    def one_node(self, type_, frames):
        kind, value, column = self.take()
        if kind == "number":
            self.nodes.append(self.number(value, column, type_))
            return False
        if kind != "name":
            raise ProgramSyntaxError(f"expected a node, found {value!r}", column)
        if type_ in sets.PARAMETER_TYPES:
            raise ProgramSyntaxError(
                f"expected an integer {type_.__name__} parameter, found node {value!r}", column
            )
        if value.lower() in ("nan", "inf", "infinity"):
            raise ProgramSyntaxError(
                f"constant {value!r} refused: nan and inf are not allowed", column
            )
        if value not in self.pset.nodes:
            raise ProgramSyntaxError(
                f"unknown node {value!r} in the {self.pset.set_name} set", column
            )
        args, ret = self.pset.nodes[value]
        if ret is not type_:
            raise ProgramSyntaxError(
                f"node {value!r} gives a {_type_name(ret)} where a {_type_name(type_)} is needed",
                column,
            )
        self.nodes.append(self.pset.mapping[value])
        has_parens = self.peek()[:2] == ("punct", "(")
        if not args:
            if has_parens:
                raise ProgramSyntaxError(f"node {value!r} takes no children", self.peek()[2])
            return False
        if not has_parens:
            raise ProgramSyntaxError(f"node {value!r} needs {len(args)} children", column)
        self.take()
        frames.append([value, args, 0])
        return True

    def number(self, text, column, type_):
        if len(text) > MAX_DIGITS:
            raise ProgramSyntaxError(
                f"number {_shown(text)} is longer than {MAX_DIGITS} characters", column
            )
        if type_ in sets.PARAMETER_TYPES:
            if not _INTEGER.fullmatch(text):
                raise ProgramSyntaxError(
                    f"a {type_.__name__} parameter must be an integer literal, found {text!r}",
                    column,
                )
            try:
                return sets.parameter(self.pset, type_, int(text))
            except ValueError as error:
                raise ProgramSyntaxError(str(error), column) from None
        if _INTEGER.fullmatch(text):
            raise ProgramSyntaxError(
                f"integer {text} where a {_type_name(type_)} is needed "
                "(float constants hold a '.' or an exponent)",
                column,
            )
        if type_ is not sets.Number:
            raise ProgramSyntaxError(
                f"constant {text} where a {_type_name(type_)} is needed", column
            )
        if not _FLOAT.fullmatch(text):
            raise ProgramSyntaxError(f"malformed number {text!r}", column)
        value = float(text)
        if not math.isfinite(value):
            raise ProgramSyntaxError(f"constant {text} is not finite", column)
        return sets.constant(self.pset, value)


def _type_name(type_):
    return "number" if type_ is sets.Number else type_.__name__


def parse_program(text, pset, check_limits=True):
    """Return the ``gp.PrimitiveTree`` of the behaviour line ``text`` for ``pset``.

    Raises :class:`ProgramSyntaxError` (a ``ValueError``) naming the column of
    an unknown node, a wrong number of children, a parameter out of range, a
    malformed or non-finite number, or a tree beyond the size limits of
    ``pset.rules``. ADF calls inside ADF bodies are repaired to 0.0.
    """
    nodes = _fast_nodes(text, pset)
    if nodes is None:  # not a plain valid line: the careful reader says what is wrong
        nodes = _careful_nodes(text, pset, check_limits)
    tree = sets.repair(gp.PrimitiveTree(nodes), pset)
    if check_limits:
        try:
            sets.check_limits(tree, pset.rules)
        except ValueError as error:
            raise ProgramSyntaxError(str(error), 1) from None
    return tree


def _careful_nodes(text, pset, check_limits=True):
    parser = _Parser(text, pset)
    if not parser.tokens:
        raise ProgramSyntaxError("empty program", 1)
    first = parser.peek()
    if first[:2] != ("name", "RETURN"):
        raise ProgramSyntaxError(f"a program starts with RETURN, found {first[1]!r}", first[2])
    parser.tree(pset.rules if check_limits else None)
    kind, value, column = parser.peek()
    if kind != "end":
        raise ProgramSyntaxError(f"unexpected {value!r} after the end of the program", column)
    return parser.nodes


_FAST_TOKEN = re.compile(r"[^\s(),]+|[(),]")


def _parameter_index(pset):
    index = getattr(pset, "_parameter_index", None)
    if index is None:
        index = {}
        for type_ in sets.PARAMETER_TYPES:
            for term in pset.terminals.get(type_, ()):
                index.setdefault((type_, term.value), term)
        pset._parameter_index = index
    return index


def _fast_nodes(text, pset):
    """The nodes of a valid line, read quickly; ``None`` at the first doubt.

    Evolution parses every program it sends to a worker, so the common case of
    a well-formed line takes this short path; anything unusual (a bad token, a
    wrong type, a missing comma, a parameter out of range, ``nan``) returns
    ``None`` and the careful reader above gives the error with its column.
    """
    tokens = _FAST_TOKEN.findall(text)
    nodes, frames = [], []  # frames: [argument types, index of the child being read]
    known, mapping, parameters = pset.nodes, pset.mapping, _parameter_index(pset)
    expected, i, n = sets.Program, 0, len(tokens)
    while True:
        if i >= n:
            return None
        token = tokens[i]
        i += 1
        spec = known.get(token)
        if spec is not None:
            args, ret = spec
            if ret is not expected:
                return None
            nodes.append(mapping[token])
            if args:
                if i >= n or tokens[i] != "(":
                    return None
                i += 1
                frames.append([args, 0])
                expected = args[0]
                continue
            if i < n and tokens[i] == "(":
                return None
        elif expected in sets.PARAMETER_TYPES:
            if len(token) > MAX_DIGITS or not _INTEGER.fullmatch(token):
                return None
            node = parameters.get((expected, int(token)))
            if node is None:
                return None
            nodes.append(node)
        elif expected is sets.Number and len(token) <= MAX_DIGITS and _FLOAT.fullmatch(token):
            value = float(token)
            if not math.isfinite(value):
                return None
            nodes.append(sets.constant(pset, value))
        else:
            return None
        while frames:
            frame = frames[-1]
            frame[1] += 1
            if frame[1] < len(frame[0]):
                if i >= n or tokens[i] != ",":
                    return None
                i += 1
                expected = frame[0][frame[1]]
                break
            if i >= n or tokens[i] != ")":
                return None
            i += 1
            frames.pop()
        else:
            return nodes if i == n else None


def format_program(tree):
    """Return the behaviour line of ``tree`` (its DEAP string)."""
    return str(tree)
