"""The soldier primitive sets, as DEAP ``PrimitiveSetTyped`` objects built by factories.

The paper's three sets (RULES section 7), and ours that add a node to one:

- ``plain``: Table 1 of the paper; every node returns a float.
- ``stack``: Tables 1 and 2 (IHaveBeen / IWannaGo stacks, DO nodes, IFXGT...).
- ``typed``: the strongly typed variant (``docs/programs.md``): conditions are
  booleans, actions are their own type (so the main tree always chooses one),
  cells are values, numbers are floats.
- ``typed-sneak``, ``typed-stealth``, ``stack-sneak``, ``stack-stalk``, ``stack-stealth``:
  the typed or stack set and SNEAK_UP (and I_CAN_SNEAK_UP, or DISTANCE_TO_ENEMY, then
  IF_I_CAN_SNEAK_UP), ``docs/programs.md``.

Every tree's root is ``RETURN`` with five children: the main tree and the bodies
of ADF1..ADF4. Node parameters (register index, relative direction, coordinate
threshold, distance, DO mode) are typed constant children, so crossover only
swaps a parameter for another of the same kind; float constants are DEAP
ephemerals drawn uniformly in [0, 20].

DEAP's generators ask, at every depth below the chosen height, for a
*primitive* of the slot's type, and raise when the type has none. A parameter
type has only constants, so each of its values is also registered as an
arity-0 :class:`ParameterChoice` among the type's primitives; :func:`repair`
turns those back into plain terminals, so trees hold one kind of parameter node.
"""

import random
from functools import cache

from deap import gp

from soldier_deap.programs import nodes
from soldier_deap.programs.shape import height
from soldier_deap.rules import DEFAULT_RULES

# -- the types ---------------------------------------------------------------


class Program:
    """Type of the RETURN root."""


class Action:
    """Typed set: a subtree that ends the run with an action."""


class Bool:
    """Typed set: a condition."""


class Cell:
    """Typed set: a cell of the map (or no cell)."""


class Register:
    """Parameter: a register index to read, 0..registers-1."""


class StoreRegister:
    """Parameter: a register index to write, 3..registers-1 (R0..R2 are read-only)."""


class Direction:
    """Parameter: a relative direction 0..7 (eighths of a turn clockwise of the facing)."""


class Threshold:
    """Parameter: a coordinate threshold 1..20 of IFXGT / IFYGT."""


class Distance:
    """Parameter: a distance 1..19 of PUSH_TARGET_POSITION."""


class Mode:
    """Parameter: a DO node's mode, 1 = one child at random, 0 = all, the largest value."""


Number = float
"""Numbers are Python floats in every set."""

PARAMETER_TYPES = (Register, StoreRegister, Direction, Threshold, Distance, Mode)


def parameter_values(type_, rules=DEFAULT_RULES):
    """Return the allowed integer values of a parameter type, as a ``range``."""
    return {
        Register: range(0, rules.registers),
        StoreRegister: range(3, rules.registers),
        Direction: range(0, 8),
        Threshold: range(1, 21),
        Distance: range(1, 20),
        Mode: range(0, 2),
    }[type_]


class ParameterChoice(gp.Primitive):
    """An integer parameter offered where DEAP's generator asks for a primitive.

    It has arity 0 and prints as its value, exactly like the parameter's
    terminal; :func:`repair` replaces it by that terminal.
    """

    __slots__ = ("value",)

    def __init__(self, value, ret):
        super().__init__(str(value), (), ret)
        self.value = value

    def format(self):
        """Return the value as the tree string shows it."""
        return str(self.value)


def random_constant():
    """Return a new float constant, uniform in [0, 20] (DEAP's global ``random``)."""
    return random.uniform(0.0, 20.0)


CONSTANT = "CONSTANT"
"""Name of the float-constant ephemeral in every set."""

# -- the node tables -----------------------------------------------------------
# Each set's nodes, in the order it registers them (the order of DEAP's draws, which fixes
# what a seed makes): name -> (argument types, return type). What a node does and how it
# lowers is its row of the node table (:mod:`.nodes`).

_N = Number
PLAIN_NODES = {
    "ADD": ((_N, _N), _N),
    "SUBTRACT": ((_N, _N), _N),
    "IFGTZ": ((_N, _N, _N), _N),
    "IF_I_AM_HURT": ((_N, _N), _N),
    "IF_I_CAN_SEE_IT": ((_N, _N), _N),
    "IF_I_HAVE_SEEN_IT": ((_N, _N), _N),
    "IF_I_HAVE_HURT_IT": ((_N, _N), _N),
    "IF_WE_SEE_EACH_OTHER": ((_N, _N), _N),
    "STORE_IN_REGISTER": ((StoreRegister, _N), _N),
    "MY_X_POS": ((), _N),
    "MY_Y_POS": ((), _N),
    "MY_DIRECTION": ((), _N),
    "DISTANCE_IN_DIRECTION": ((Direction,), _N),
    "TURN_LEFT": ((), _N),
    "TURN_RIGHT": ((), _N),
    "TURN_AROUND": ((), _N),
    "MOVE_FORWARD": ((), _N),
    "MOVE_BACKWARD": ((), _N),
    "MOVE_LEFT": ((), _N),
    "MOVE_RIGHT": ((), _N),
    "UNDO_MOVE": ((), _N),
    "SHOOT": ((), _N),
    "RECALL_REGISTER": ((Register,), _N),
}

STACK_NODES = {
    **PLAIN_NODES,
    "DO_TWO": ((Mode, _N, _N), _N),
    "DO_THREE": ((Mode, _N, _N, _N), _N),
    "IFXGT": ((Threshold, _N, _N), _N),
    "IFYGT": ((Threshold, _N, _N), _N),
    "IF_IWG_CLOSE": ((_N, _N), _N),
    "IF_IHB_CLOSE": ((_N, _N), _N),
    "PUSH_MY_POSITION": ((), _N),
    "PUSH_TARGET_POSITION": ((Direction, Distance), _N),
    "DISTANCE_TO_IHB": ((), _N),
    "DISTANCE_TO_IWG": ((), _N),
    "PUSH_SAFE_POSITION": ((), _N),
    "TURN_TO_IHB": ((), _N),
    "TURN_TO_IWG": ((), _N),
    "MOVE_TO_IHB": ((), _N),
    "MOVE_TO_IWG": ((), _N),
    "POP_IHB": ((), _N),
    "POP_IWG": ((), _N),
}

_ACTIONS = ("MOVE_FORWARD", "MOVE_BACKWARD", "MOVE_LEFT", "MOVE_RIGHT", "UNDO_MOVE", "SHOOT")
_A, _B, _C = Action, Bool, Cell
TYPED_NODES = {
    # actions and the control flow that chooses one
    **{name: ((), _A) for name in _ACTIONS + ("MOVE_TO_IHB", "MOVE_TO_IWG", "NOTHING")},
    "MOVE_TO": ((_C,), _A),
    "IF": ((_B, _A, _A), _A),
    "IFGTZ": ((_N, _A, _A), _A),
    "DO_TWO": ((Mode, _N, _A), _A),
    "DO_THREE": ((Mode, _N, _N, _A), _A),
    # conditions
    **{
        name: ((), _B)
        for name in (
            "I_AM_HURT",
            "I_CAN_SEE_IT",
            "I_HAVE_SEEN_IT",
            "I_HAVE_HURT_IT",
            "WE_SEE_EACH_OTHER",
            "IWG_CLOSE",
            "IHB_CLOSE",
        )
    },
    "X_GT": ((Threshold,), _B),
    "Y_GT": ((Threshold,), _B),
    "GTZ": ((_N,), _B),
    "CLOSE": ((_C,), _B),
    "NOT": ((_B,), _B),
    "AND": ((_B, _B), _B),
    "OR": ((_B, _B), _B),
    # numbers, with the side effects of turns, stores and stacks
    "ADD": ((_N, _N), _N),
    "SUBTRACT": ((_N, _N), _N),
    "IF_NUMBER": ((_B, _N, _N), _N),
    "STORE_IN_REGISTER": ((StoreRegister, _N), _N),
    "RECALL_REGISTER": ((Register,), _N),
    "DISTANCE_IN_DIRECTION": ((Direction,), _N),
    "PUSH_TARGET_POSITION": ((Direction, Distance), _N),
    **{
        name: ((), _N)
        for name in (
            "MY_X_POS",
            "MY_Y_POS",
            "MY_DIRECTION",
            "TURN_LEFT",
            "TURN_RIGHT",
            "TURN_AROUND",
            "TURN_TO_IHB",
            "TURN_TO_IWG",
            "PUSH_MY_POSITION",
            "PUSH_SAFE_POSITION",
            "DISTANCE_TO_IHB",
            "DISTANCE_TO_IWG",
            "POP_IHB",
            "POP_IWG",
        )
    },
    "PUSH_IHB": ((_C,), _N),
    "PUSH_IWG": ((_C,), _N),
    "DISTANCE_TO": ((_C,), _N),
    "TURN_TO": ((_C,), _N),
    # cells
    **{
        name: ((), _C)
        for name in ("MY_POSITION", "ENEMY_POSITION", "SAFE_POSITION", "TOP_IHB", "TOP_IWG")
    },
    "TARGET_POSITION": ((Direction, Distance), _C),
}

TYPED_SNEAK_NODES = {**TYPED_NODES, "SNEAK_UP": ((), _A)}
"""The typed set and SNEAK_UP (``docs/programs.md``): registered after the typed set's
nodes, so it is a set of its own and the typed set's seeds make what they made."""

TYPED_STEALTH_NODES = {**TYPED_SNEAK_NODES, "I_CAN_SNEAK_UP": ((), _B)}
"""The typed-sneak set and I_CAN_SNEAK_UP (``docs/programs.md``), a set of its own in turn."""

STACK_SNEAK_NODES = {**STACK_NODES, "SNEAK_UP": ((), _N)}
"""The stack set and SNEAK_UP (``docs/programs.md``), an action that, as every stack-set
action, returns 0.0 and ends the run: the stack set's walk-up in one node (its own takes 47,
``docs/quality.md``, session 10). Registered after the stack set's nodes, so the stack set's
seeds make what they made."""

STACK_STALK_NODES = {**STACK_SNEAK_NODES, "DISTANCE_TO_ENEMY": ((), _N)}
"""The stack-sneak set and DISTANCE_TO_ENEMY (``docs/programs.md``): the stack set has no
distance to the enemy, so a walk-up by SNEAK_UP could not tell when to stop and shoot; with
it, ``IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, 1.5), SNEAK_UP, SHOOT)`` is the typed set's
walk-up."""

STACK_STEALTH_NODES = {**STACK_STALK_NODES, "IF_I_CAN_SNEAK_UP": ((_N, _N), _N)}
"""The stack-stalk set and IF_I_CAN_SNEAK_UP (``docs/programs.md``): the ``typed-stealth``
set's I_CAN_SNEAK_UP in the stack set's form (child 1 where SNEAK_UP's step begins a path
the enemy, as last seen, does not see, else child 2), so a stack-set walk-up can break off
where it would walk into the enemy's sight."""

ADF_NAMES = ("ADF1", "ADF2", "ADF3", "ADF4")


def _build(name, signatures, main_type, rules):
    pset = gp.PrimitiveSetTyped(name, [], Program)
    pset.addPrimitive(
        nodes.NODES["RETURN"].build,
        [main_type, Number, Number, Number, Number],
        Program,
        "RETURN",
    )
    for node, (args, ret) in signatures.items():
        function = nodes.NODES[node].build
        if args:
            pset.addPrimitive(function, list(args), ret, node)
        else:
            pset.addTerminal(function, ret, node)
    for adf in ADF_NAMES:
        pset.addTerminal(nodes.NODES[adf].build, Number, adf)
    pset.addEphemeralConstant(CONSTANT, random_constant, Number)
    used = {t for args, ret in signatures.values() for t in args}
    for type_ in PARAMETER_TYPES:
        if type_ not in used:
            continue
        for value in parameter_values(type_, rules):
            # DEAP draws a type's terminals uniformly; a DO node is made in mode 1
            # ("one child at random") with probability 1/3 (Table 2), so mode 0
            # is offered twice.
            for _ in range(2 if type_ is Mode and value == 0 else 1):
                pset.addTerminal(value, type_)
                pset.primitives[type_].append(ParameterChoice(value, type_))
    # Parameter terminals are all named by their digits; the tree parser looks
    # them up by type, so DEAP's name-to-node mapping must not be trusted for them.
    pset.set_name = name
    pset.main_type = main_type
    pset.nodes = {"RETURN": ((main_type,) + (Number,) * 4, Program), **signatures}
    pset.nodes.update({adf: ((), Number) for adf in ADF_NAMES})
    pset.rules = rules
    return pset


def make_plain_set(rules=DEFAULT_RULES):
    """Return a new ``PrimitiveSetTyped`` of Table 1 (all nodes return floats)."""
    return _build("plain", PLAIN_NODES, Number, rules)


def make_stack_set(rules=DEFAULT_RULES):
    """Return a new ``PrimitiveSetTyped`` of Tables 1 and 2."""
    return _build("stack", STACK_NODES, Number, rules)


def make_typed_set(rules=DEFAULT_RULES):
    """Return a new strongly typed ``PrimitiveSetTyped`` (see ``docs/programs.md``)."""
    return _build("typed", TYPED_NODES, Action, rules)


def make_typed_sneak_set(rules=DEFAULT_RULES):
    """Return a new ``typed-sneak`` set: the typed set and the action SNEAK_UP."""
    return _build("typed-sneak", TYPED_SNEAK_NODES, Action, rules)


def make_typed_stealth_set(rules=DEFAULT_RULES):
    """Return a new ``typed-stealth`` set: the typed-sneak set and the condition I_CAN_SNEAK_UP."""
    return _build("typed-stealth", TYPED_STEALTH_NODES, Action, rules)


def make_stack_sneak_set(rules=DEFAULT_RULES):
    """Return a new ``stack-sneak`` set: the stack set and the action SNEAK_UP."""
    return _build("stack-sneak", STACK_SNEAK_NODES, Number, rules)


def make_stack_stalk_set(rules=DEFAULT_RULES):
    """Return a new ``stack-stalk`` set: the stack-sneak set and DISTANCE_TO_ENEMY."""
    return _build("stack-stalk", STACK_STALK_NODES, Number, rules)


def make_stack_stealth_set(rules=DEFAULT_RULES):
    """Return a new ``stack-stealth`` set: the stack-stalk set and IF_I_CAN_SNEAK_UP."""
    return _build("stack-stealth", STACK_STEALTH_NODES, Number, rules)


PRIMITIVE_SETS = {
    "plain": make_plain_set,
    "stack": make_stack_set,
    "typed": make_typed_set,
    "typed-sneak": make_typed_sneak_set,
    "typed-stealth": make_typed_stealth_set,
    "stack-sneak": make_stack_sneak_set,
    "stack-stalk": make_stack_stalk_set,
    "stack-stealth": make_stack_stealth_set,
}
"""Registry of primitive set factories by name."""


def make_pset(name, rules=DEFAULT_RULES):
    """Return a new primitive set by registry name (``plain``, ``stack``, ``typed``...)."""
    try:
        factory = PRIMITIVE_SETS[name]
    except KeyError:
        known = ", ".join(sorted(PRIMITIVE_SETS))
        raise ValueError(f"unknown primitive set {name!r}; known sets: {known}") from None
    return factory(rules)


def get_pset(name, rules=DEFAULT_RULES):
    """Return a shared primitive set by name (built once per process and rules)."""
    return _shared_pset(name, rules)


@cache
def _shared_pset(name, rules):
    # One cache entry per (name, rules), however the caller passed them.
    return make_pset(name, rules)


# -- trees: constants, parameters, repair, limits ------------------------------


def constant(pset, value):
    """Return a float-constant node of ``pset`` holding ``value``."""
    node = object.__new__(pset.mapping[CONSTANT])
    node.value = float(value)
    return node


def parameter(pset, type_, value):
    """Return the terminal of parameter type ``type_`` with integer ``value``."""
    for term in pset.terminals[type_]:
        if term.value == value:
            return term
    allowed = parameter_values(type_, pset.rules)
    raise ValueError(
        f"{type_.__name__} parameter {value} out of range {allowed.start}..{allowed.stop - 1}"
    )


def adf_body_slices(tree):
    """Return the five slices of the root's children: main tree, ADF1..ADF4 bodies."""
    slices = []
    start = 1
    for _ in range(5):
        span = tree.searchSubtree(start)
        slices.append(span)
        start = span.stop
    return slices


def repair(tree, pset):
    """Make ``tree`` a valid program of ``pset`` in place, and return it.

    An ADF call inside an ADF body becomes the constant 0.0 (RULES section 7),
    and a :class:`ParameterChoice` left by DEAP's generators becomes the
    parameter's terminal. Raises ``ValueError`` when the root is not RETURN.
    """
    if not tree or tree[0].name != "RETURN":
        raise ValueError("a program's root must be RETURN with five children")
    for i, node in enumerate(tree):
        if isinstance(node, ParameterChoice):
            tree[i] = parameter(pset, node.ret, node.value)
    for span in adf_body_slices(tree)[1:]:
        for i in range(span.start, span.stop):
            if tree[i].name in ADF_NAMES:
                tree[i] = constant(pset, 0.0)
    return tree


def within_limits(tree, rules=DEFAULT_RULES):
    """Whether ``tree`` keeps ``rules``' node and height limits (RULES 7): the one test.

    :func:`check_limits` raises by it; variation (``evolution.operators.limit``)
    makes the same test on its children with the height it already knows.
    """
    return len(tree) <= rules.max_nodes and height(tree) <= rules.max_height


def check_limits(tree, rules=DEFAULT_RULES):
    """Raise ``ValueError`` if ``tree`` has more nodes or height than ``rules`` allow."""
    if within_limits(tree, rules):
        return
    if len(tree) > rules.max_nodes:
        raise ValueError(f"program has {len(tree)} nodes, more than the limit {rules.max_nodes}")
    raise ValueError(f"program has height {height(tree)}, more than the limit {rules.max_height}")


def gen_program(pset, min_=2, max_=6, rng=None, kind="half_and_half"):
    """Return a new random program of ``pset`` grown by DEAP's own generators.

    ``kind`` is ``"half_and_half"``, ``"full"`` or ``"grow"``; ``min_ >= 1``
    (a program is at least RETURN and its children). ``rng`` (a
    ``random.Random``) drives DEAP's global ``random`` for this call only, and
    its state advances as if it had made the draws.
    """
    if min_ < 1 or max_ < min_:
        raise ValueError(f"need 1 <= min_ <= max_, got min_={min_}, max_={max_}")
    generator = {"half_and_half": gp.genHalfAndHalf, "full": gp.genFull, "grow": gp.genGrow}[kind]
    if rng is None:
        return repair(gp.PrimitiveTree(generator(pset, min_, max_)), pset)
    saved = random.getstate()
    random.setstate(rng.getstate())
    try:
        tree = gp.PrimitiveTree(generator(pset, min_, max_))
        rng.setstate(random.getstate())
    finally:
        random.setstate(saved)
    return repair(tree, pset)
