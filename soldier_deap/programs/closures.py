"""What every program node does, as closure builders for DEAP's ``gp.compile``.

This is the readable statement of RULES sections 4 and 7. The primitive sets
(:mod:`soldier_deap.programs.sets`) register these functions, so compiling a
tree with ``gp.compile`` turns it into nested closures, the way DEAP's
artificial-ant example does. Every closure takes the battle ``b`` (a
:class:`soldier_deap.engine.reference.Battle`) and returns the node's value.

An action node raises :class:`ActionTaken`: the first action reached ends the
whole run, also from inside an ADF body, and exceptions say that in one line.
Float constants compile to bare floats and integer parameters to ints, so
builders wrap a constant child with :func:`_value` before calling it.
"""

from soldier_deap import codes


class ActionTaken(Exception):  # noqa: N818 - it is a signal, not an error
    """Raised by an action node: ends the run of the program with ``action``.

    ``cell`` is the target cell of the typed set's MOVE_TO, else ``codes.NO_CELL``.
    """

    def __init__(self, action, cell=codes.NO_CELL):
        super().__init__(action)
        self.action = action
        self.cell = cell


def _value(child):
    """Return ``child`` as a closure; a float constant becomes one returning it."""
    if callable(child):
        return child
    constant = float(child)
    return lambda b: constant


# -- the root ---------------------------------------------------------------


class Program:
    """A compiled program: the main tree and the bodies of ADF1..ADF4."""

    __slots__ = ("main", "adfs")

    def __init__(self, main, adfs):
        self.main = main
        self.adfs = adfs

    def __call__(self, b):
        """Run the main tree on battle ``b``; ADF calls go to this program's bodies."""
        b.adfs = self.adfs
        return self.main(b)


def RETURN(main, adf1, adf2, adf3, adf4):  # noqa: N802 - node names are the paper's
    """Root: run the main tree; children 2..5 are the ADF bodies."""
    return Program(_value(main), tuple(_value(a) for a in (adf1, adf2, adf3, adf4)))


def _adf(index):
    def call(b):
        return b.adfs[index](b)

    call.__name__ = f"ADF{index + 1}"
    return call


ADF1, ADF2, ADF3, ADF4 = (_adf(i) for i in range(4))

# -- arithmetic and control -------------------------------------------------


def ADD(x, y):  # noqa: N802
    """Sum of the two children."""
    x, y = _value(x), _value(y)
    return lambda b: x(b) + y(b)


def SUBTRACT(x, y):  # noqa: N802
    """Child 1 minus child 2."""
    x, y = _value(x), _value(y)
    return lambda b: x(b) - y(b)


def IFGTZ(test, yes, no):  # noqa: N802
    """Child 2 if child 1 is greater than zero, else child 3."""
    test, yes, no = _value(test), _value(yes), _value(no)
    return lambda b: yes(b) if test(b) > 0.0 else no(b)


def _branch(name, condition, doc):
    def build(yes, no):
        yes, no = _value(yes), _value(no)
        return lambda b: yes(b) if condition(b) else no(b)

    build.__name__ = name
    build.__doc__ = doc
    return build


IF_I_AM_HURT = _branch("IF_I_AM_HURT", lambda b: b.good.health == codes.INJURED, "If injured.")
IF_I_CAN_SEE_IT = _branch("IF_I_CAN_SEE_IT", lambda b: b.good_sees(), "If it sees the enemy.")
IF_I_HAVE_SEEN_IT = _branch("IF_I_HAVE_SEEN_IT", lambda b: b.good.seen, "If it has seen it.")
IF_I_HAVE_HURT_IT = _branch("IF_I_HAVE_HURT_IT", lambda b: b.good.hurt_it, "If it has hit it.")
IF_WE_SEE_EACH_OTHER = _branch(
    "IF_WE_SEE_EACH_OTHER", lambda b: b.good_sees() and b.bad_sees(), "If both see each other."
)
IF_IWG_CLOSE = _branch("IF_IWG_CLOSE", lambda b: b.close(b.top(b.good.iwg)), "IWG top near.")
IF_IHB_CLOSE = _branch("IF_IHB_CLOSE", lambda b: b.close(b.top(b.good.ihb)), "IHB top near.")
IF_I_CAN_SNEAK_UP = _branch(
    "IF_I_CAN_SNEAK_UP", lambda b: b.can_sneak_up(), "If SNEAK_UP's step begins a hidden path."
)


def IFXGT(threshold, yes, no):  # noqa: N802
    """Child 1 if my x is greater than the threshold parameter, else child 2."""
    yes, no = _value(yes), _value(no)
    return lambda b: yes(b) if b.good_xy()[0] > threshold else no(b)


def IFYGT(threshold, yes, no):  # noqa: N802
    """Child 1 if my y is greater than the threshold parameter, else child 2."""
    yes, no = _value(yes), _value(no)
    return lambda b: yes(b) if b.good_xy()[1] > threshold else no(b)


def _do(mode, children):
    children = tuple(_value(c) for c in children)
    if mode == 1:
        # One child chosen at random at each run: a draw from the battle's stream.
        return lambda b: children[b.stream.below(len(children))](b)

    def all_children(b):
        best = children[0](b)
        for child in children[1:]:
            best = max(best, child(b))
        return best

    return all_children


def DO_TWO(mode, x, y):  # noqa: N802
    """Mode 1: one child at random; mode 0: both in order, the larger value."""
    return _do(mode, (x, y))


def DO_THREE(mode, x, y, z):  # noqa: N802
    """Mode 1: one child at random; mode 0: all three in order, the largest value."""
    return _do(mode, (x, y, z))


# -- registers and senses ---------------------------------------------------


def STORE_IN_REGISTER(register, x):  # noqa: N802
    """Store child's value in the register parameter (3..7) and return it."""
    x = _value(x)

    def store(b):
        value = x(b)
        b.good.registers[register] = value
        return value

    return store


def RECALL_REGISTER(register):  # noqa: N802
    """The value of the register parameter."""
    return lambda b: b.good.registers[register]


def MY_X_POS(b):  # noqa: N802
    """My x, 1..19."""
    return float(b.good_xy()[0])


def MY_Y_POS(b):  # noqa: N802
    """My y, 1..19."""
    return float(b.good_xy()[1])


def MY_DIRECTION(b):  # noqa: N802
    """My facing, 1..8."""
    return float(b.good.facing)


def DISTANCE_IN_DIRECTION(relative):  # noqa: N802
    """Floor cells before the wall on the ray in the relative direction parameter."""
    return lambda b: float(b.wall_distance(relative))


def DISTANCE_TO_IHB(b):  # noqa: N802
    """Euclidean distance to the IHB top, 0.0 when empty."""
    return b.distance_to(b.top(b.good.ihb))


def DISTANCE_TO_IWG(b):  # noqa: N802
    """Euclidean distance to the IWG top, 0.0 when empty."""
    return b.distance_to(b.top(b.good.iwg))


def DISTANCE_TO_ENEMY(b):  # noqa: N802
    """``stack-stalk``: Euclidean distance to the enemy's cell as last seen, 0.0 before."""
    return b.distance_to(b.enemy_last_seen())


# -- turns: they take effect at once, and the soldier looks after each -------


def TURN_LEFT(b):  # noqa: N802
    """45 degrees counter-clockwise; 1.0 if it now sees the enemy."""
    return b.turn(-1)


def TURN_RIGHT(b):  # noqa: N802
    """45 degrees clockwise; 1.0 if it now sees the enemy."""
    return b.turn(1)


def TURN_AROUND(b):  # noqa: N802
    """180 degrees; 1.0 if it now sees the enemy."""
    return b.turn(4)


def TURN_TO_IHB(b):  # noqa: N802
    """Face the IHB top (no turn when empty or on it), look; 1.0 if it sees."""
    return b.turn_to(b.top(b.good.ihb))


def TURN_TO_IWG(b):  # noqa: N802
    """Face the IWG top (no turn when empty or on it), look; 1.0 if it sees."""
    return b.turn_to(b.top(b.good.iwg))


# -- stacks -----------------------------------------------------------------


def PUSH_MY_POSITION(b):  # noqa: N802
    """Push my cell onto IHB."""
    b.push(b.good.ihb, b.good.cell)
    return 0.0


def PUSH_TARGET_POSITION(relative, distance):  # noqa: N802
    """Push onto IWG the cell ``distance`` along the ray in the relative direction."""

    def push(b):
        b.push(b.good.iwg, b.target_cell(relative, distance))
        return 0.0

    return push


def PUSH_SAFE_POSITION(b):  # noqa: N802
    """Push onto IWG the nearest safe cell, if the enemy has been seen."""
    b.push(b.good.iwg, b.safe_cell())
    return 0.0


def POP_IHB(b):  # noqa: N802
    """Pop IHB (nothing when empty)."""
    if b.good.ihb:
        b.good.ihb.pop()
    return 0.0


def POP_IWG(b):  # noqa: N802
    """Pop IWG (nothing when empty)."""
    if b.good.iwg:
        b.good.iwg.pop()
    return 0.0


# -- actions ----------------------------------------------------------------


def _action(name, code):
    def act(b):
        raise ActionTaken(code)

    act.__name__ = name
    act.__doc__ = f"Action {name}: ends the run."
    return act


MOVE_FORWARD = _action("MOVE_FORWARD", codes.MOVE_FORWARD)
MOVE_BACKWARD = _action("MOVE_BACKWARD", codes.MOVE_BACKWARD)
MOVE_LEFT = _action("MOVE_LEFT", codes.MOVE_LEFT)
MOVE_RIGHT = _action("MOVE_RIGHT", codes.MOVE_RIGHT)
UNDO_MOVE = _action("UNDO_MOVE", codes.UNDO_MOVE)
SHOOT = _action("SHOOT", codes.SHOOT)
MOVE_TO_IHB = _action("MOVE_TO_IHB", codes.MOVE_TO_IHB)
MOVE_TO_IWG = _action("MOVE_TO_IWG", codes.MOVE_TO_IWG)
NOTHING = _action("NOTHING", codes.NOTHING)
SNEAK_UP = _action("SNEAK_UP", codes.SNEAK_UP)

# -- the strongly typed set's own nodes (booleans and cells) ------------------


def IF(test, yes, no):  # noqa: N802
    """Typed: child 2 if the boolean child 1 holds, else child 3."""
    return lambda b: yes(b) if test(b) else no(b)


def IF_NUMBER(test, yes, no):  # noqa: N802
    """Typed: the number child 2 if the boolean child 1 holds, else child 3."""
    yes, no = _value(yes), _value(no)
    return lambda b: yes(b) if test(b) else no(b)


def NOT(x):  # noqa: N802
    """Typed: boolean negation."""
    return lambda b: not x(b)


def AND(x, y):  # noqa: N802
    """Typed: child 2 is evaluated only when child 1 holds (short circuit)."""
    return lambda b: x(b) and y(b)


def OR(x, y):  # noqa: N802
    """Typed: child 2 is evaluated only when child 1 does not hold (short circuit)."""
    return lambda b: x(b) or y(b)


def GTZ(x):  # noqa: N802
    """Typed: the number child is greater than zero."""
    x = _value(x)
    return lambda b: x(b) > 0.0


def X_GT(threshold):  # noqa: N802
    """Typed: my x is greater than the threshold parameter."""
    return lambda b: b.good_xy()[0] > threshold


def Y_GT(threshold):  # noqa: N802
    """Typed: my y is greater than the threshold parameter."""
    return lambda b: b.good_xy()[1] > threshold


def I_AM_HURT(b):  # noqa: N802
    """Typed: I am injured."""
    return b.good.health == codes.INJURED


def I_CAN_SEE_IT(b):  # noqa: N802
    """Typed: I see the enemy."""
    return b.good_sees()


def I_HAVE_SEEN_IT(b):  # noqa: N802
    """Typed: I have seen the enemy."""
    return b.good.seen


def I_HAVE_HURT_IT(b):  # noqa: N802
    """Typed: I have hit the enemy."""
    return b.good.hurt_it


def WE_SEE_EACH_OTHER(b):  # noqa: N802
    """Typed: I see the enemy and it sees me."""
    return b.good_sees() and b.bad_sees()


def I_CAN_SNEAK_UP(b):  # noqa: N802
    """Typed (``typed-stealth``): SNEAK_UP's step now begins a path the enemy does not see."""
    return b.can_sneak_up()


def IWG_CLOSE(b):  # noqa: N802
    """Typed: the IWG top is at distance < 2 (false when empty)."""
    return b.close(b.top(b.good.iwg))


def IHB_CLOSE(b):  # noqa: N802
    """Typed: the IHB top is at distance < 2 (false when empty)."""
    return b.close(b.top(b.good.ihb))


def CLOSE(cell):  # noqa: N802
    """Typed: the cell is at distance < 2 (false for no cell)."""
    return lambda b: b.close(cell(b))


def MY_POSITION(b):  # noqa: N802
    """Typed cell: my cell."""
    return b.good.cell


def ENEMY_POSITION(b):  # noqa: N802
    """Typed cell: the enemy's cell as last seen (no cell before it is seen)."""
    return b.enemy_last_seen()


def SAFE_POSITION(b):  # noqa: N802
    """Typed cell: PUSH_SAFE_POSITION's cell (no cell if none or never seen)."""
    return b.safe_cell()


def TOP_IHB(b):  # noqa: N802
    """Typed cell: the IHB top (no cell when empty)."""
    return b.top(b.good.ihb)


def TOP_IWG(b):  # noqa: N802
    """Typed cell: the IWG top (no cell when empty)."""
    return b.top(b.good.iwg)


def TARGET_POSITION(relative, distance):  # noqa: N802
    """Typed cell: PUSH_TARGET_POSITION's cell."""
    return lambda b: b.target_cell(relative, distance)


def PUSH_IHB(cell):  # noqa: N802
    """Typed: push the cell onto IHB (nothing for no cell); 0.0."""

    def push(b):
        b.push(b.good.ihb, cell(b))
        return 0.0

    return push


def PUSH_IWG(cell):  # noqa: N802
    """Typed: push the cell onto IWG (nothing for no cell); 0.0."""

    def push(b):
        b.push(b.good.iwg, cell(b))
        return 0.0

    return push


def DISTANCE_TO(cell):  # noqa: N802
    """Typed: Euclidean distance to the cell, 0.0 for no cell."""
    return lambda b: b.distance_to(cell(b))


def TURN_TO(cell):  # noqa: N802
    """Typed turn node: face the cell (no turn for no cell or my own), look."""
    return lambda b: b.turn_to(cell(b))


def MOVE_TO(cell):  # noqa: N802
    """Typed action: one shortest-path step towards the cell."""

    def act(b):
        raise ActionTaken(codes.MOVE_TO_CELL, cell(b))

    return act
