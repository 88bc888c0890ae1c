"""What both environments share: spaces, observations, actions, rewards, seeds.

A soldier is seen through a *view*: a reference-engine
:class:`~soldier_deap.engine.reference.Battle` whose ``good`` is that soldier
and ``bad`` its enemy. The good soldier's view is the battle itself; the
PettingZoo environment makes a mirror view for the bad soldier (:func:`mirror`),
so the engine's own methods (looks, turns, move targets, hit rolls) serve both.

An action is ``int64 [3]``: ``(turn, look_round, act)`` (see
:func:`action_space`). It runs through the battle's program slot as a tiny
program (:func:`action_program`), so the engine plays it exactly as it plays
an evolved program's turns and action.
"""

import copy
import difflib
import importlib

import numpy as np

from soldier_deap import codes
from soldier_deap.arena import Arena, get_arena
from soldier_deap.engine.reference import Battle
from soldier_deap.programs.closures import ActionTaken
from soldier_deap.records import Outcomes
from soldier_deap.rules import DEFAULT_RULES
from soldier_deap.scores import POINT_UNITS, battle_point_units


def require(name):
    """Import and return module ``name``, or fail saying how to install the extra."""
    try:
        return importlib.import_module(name)
    except ImportError as error:
        raise ImportError(
            f"soldier_deap.envs needs {name}, which is not installed: "
            "pip install -e '.[env]' in the soldier-deap clone (docs/environments.md)"
        ) from error


spaces = require("gymnasium.spaces")

NOTHING, SHOOT, MOVE = 0, 1, 2
"""Values of the ``act`` component: nothing, shoot, ``MOVE + k`` a move in relative direction k."""
ACT_NAMES = ("NOTHING", "SHOOT", *(f"MOVE_{r}" for r in range(8)))
_FACING_MOVES = {r: code for code, r in codes.MOVE_TURNS.items()}  # 0, 2, 4, 6 -> MOVE_*
FLAGS = ("sees", "has_seen", "has_hurt", "see_each_other", "watched", "heard_recently")
"""The order of the ``flags`` observation."""
NOOP = np.zeros(3, dtype=np.int64)


def action_space():
    """Return ``MultiDiscrete([8, 2, 10])``: turn, look round, act (``int64 [3]``)."""
    return spaces.MultiDiscrete([8, 2, MOVE + 8])


def observation_space(rules):
    """Return the ``Dict`` space of :func:`observe` under ``rules``."""
    edge = codes.SIZE - 2
    i64 = np.int64
    return spaces.Dict(
        {
            "position": spaces.Box(1, edge, (2,), i64),
            "facing": spaces.Discrete(8, start=1),
            "health": spaces.Discrete(3),
            "flags": spaces.MultiBinary(len(FLAGS)),
            "sight": spaces.MultiBinary(8),
            "enemy": spaces.Box(np.zeros(3, i64), np.array([edge, edge, 8], i64), dtype=i64),
            "walls": spaces.Box(0, codes.SIZE - 3, (8,), i64),
            "heard": spaces.Discrete(9),
            "stacks": spaces.Box(0, rules.stack_size, (2,), i64),
            "step": spaces.Box(0, rules.steps, (1,), i64),
        }
    )


def observe(view):
    """Return what ``view.good`` senses between steps ``view.t`` and ``view.t + 1``.

    Nothing is changed (no look). ``sight`` and ``walls`` are indexed by the
    relative direction ``r`` (0 ahead, clockwise); ``heard`` is 0, or 1 + the
    relative direction towards the shot it heard in step ``view.t``.

    Args:
        view: A battle, or the mirror view of its bad soldier.

    Returns:
        A dict in :func:`observation_space`: ``position`` int64 [2] (x, y),
        ``facing`` int64 1..8, ``health`` int64 0..2, ``flags`` int8 [6] (see
        :data:`FLAGS`), ``sight`` int8 [8], ``enemy`` int64 [3] (R0..R2: x, y,
        facing as last seen), ``walls`` int64 [8], ``heard`` int64 0..8,
        ``stacks`` int64 [2] (IHB, IWG sizes), ``step`` int64 [1].
    """
    me, enemy, arena = view.good, view.bad, view.arena
    turned = (me.facing - 1 + np.arange(8)) % 8  # the facing index after turning by r
    sees = view.good_sees()
    recently = me.heard_step is not None and view.t + 1 - me.heard_step <= codes.RECENT_STEPS
    heard = 0
    if me.heard_step is not None and me.heard_step == view.t:
        heard = 1 + (me.heard_direction - me.facing) % 8
    flags = (sees, me.seen, me.hurt_it, sees and view.bad_sees(), view.bad_sees(), recently)
    return {
        "position": np.array(arena.xy(me.cell), dtype=np.int64),
        "facing": np.int64(me.facing),
        "health": np.int64(me.health),
        "flags": np.array(flags, dtype=np.int8),
        "sight": arena.sees[turned, me.cell, enemy.cell].astype(np.int8),
        "enemy": np.array(me.registers[:3], dtype=np.int64),
        "walls": arena.wall_dist[me.cell, turned].astype(np.int64),
        "heard": np.int64(heard),
        "stacks": np.array([len(me.ihb), len(me.iwg)], dtype=np.int64),
        "step": np.array([view.t], dtype=np.int64),
    }


def check_action(action, space):
    """Return ``action`` (3 integers: a list, tuple or integer array) as ``int64 [3]``.

    The test is the space's own ``contains``, on the action as given: as with
    Gymnasium's spaces, floats (``0.9`` is not truncated to 0), strings,
    other shapes and values out of range are refused, never converted.

    Raises:
        ValueError: When it is not in ``space`` (:func:`action_space`).
    """
    try:
        inside = space.contains(action)
    except (OverflowError, TypeError, ValueError):  # e.g. an int beyond 64 bits in a list
        inside = False
    if not inside:
        raise ValueError(f"action {action!r} is not in {space} (turn, look round, act)")
    return np.asarray(action).astype(np.int64).reshape(-1)


def action_program(action):
    """Return a program of a view that plays ``action`` as a program's run would.

    It looks round (eight right turns, each followed by a look) if asked, turns
    by ``turn`` eighths clockwise and looks, then ends the run with the action:
    a move in relative direction ``k`` of the new facing is MOVE_FORWARD,
    MOVE_RIGHT, MOVE_BACKWARD or MOVE_LEFT for even ``k``, and a one-cell
    MOVE_TO for a diagonal (no move when that step is illegal on the map).

    Args:
        action: ``int64 [3]``, ``(turn, look_round, act)``.

    Returns:
        A function of a view, for ``view.programs``; it raises ``ActionTaken``.
    """
    turn, look_round, act = (int(v) for v in action)

    def program(b):
        for _ in range(8 * look_round):
            b.turn(1)
        b.turn(turn)
        if act == SHOOT:
            raise ActionTaken(codes.SHOOT)
        if act >= MOVE:
            k = act - MOVE
            if k in _FACING_MOVES:
                raise ActionTaken(_FACING_MOVES[k])
            target = int(b.arena.step_to[b.good.cell, codes.turn(b.good.facing, k) - 1])
            if target >= 0:
                raise ActionTaken(codes.MOVE_TO_CELL, target)
        raise ActionTaken(codes.NOTHING)

    return program


def run_program(view, programs, selector):
    """Run an evolved program on ``view`` as its step's decide; return ``(action, gene)``.

    The run happens on the view's own battle and stream (its looks, DO draws,
    stack and register changes stay); then the facing is put back, and the
    returned ``int64 [3]`` action, played by the next step, turns it again.

    Args:
        view: The battle (good soldier) or its mirror view (bad soldier).
        programs: Compiled programs, one per gene.
        selector: The gene selector of a contextual individual, or ``None``.

    Returns:
        ``(action, gene)``: the step's action, ``int64 [3]``, with
        ``look_round`` 1 only if the run saw the enemy at neither its first nor
        its last facing; and the index (``int``) of the gene that ran.
    """
    me, arena = view.good, view.arena
    start, saw = me.facing, []
    look = view.look

    def recording_look():
        saw.append(look())
        return saw[-1]

    saved = view.programs, view.selector
    view.programs, view.selector, view.look = programs, selector, recording_look
    view.t += 1  # the step this decide belongs to, as the engine numbers it
    try:
        action, cell = view._good_decides()
        target = view._move_target(action, cell)
    finally:
        view.t -= 1
        view.programs, view.selector = saved
        del view.look
    final = me.facing
    sees = arena.sees[:, me.cell, view.bad.cell]
    looked = any(saw) and not (sees[start - 1] or sees[final - 1])
    if action == codes.SHOOT:
        act = SHOOT
    elif target != codes.NO_CELL:
        act = MOVE + (int(arena.toward[me.cell, target]) - final) % 8
    elif action in codes.MOVE_TURNS:  # an illegal move stays that move
        act = MOVE + codes.MOVE_TURNS[action]
    else:
        act = NOTHING
    me.facing = start
    return np.array([(final - start) % 8, int(looked), act], dtype=np.int64), view.gene


def mirror(battle):
    """Return the bad soldier's view of ``battle``: a shallow copy with the soldiers swapped."""
    view = copy.copy(battle)
    view.good, view.bad = battle.bad, battle.good
    return view


def record(view):
    """Return the :class:`BattleRecord` of the battle so far, from ``view.good``'s side."""
    return Battle.record(view)


def score_units(view, reward):
    """Return the score so far of ``view.good`` (int, 1/20 points for ``"points"``).

    ``"points"``: the point-system score of the battle so far (RULES 8), so the
    rewards of an episode (differences of this, over 20) sum to the battle's
    points. ``"outcome"``: 20 if the enemy is dead, minus 20 if it is dead.
    """
    if reward == "outcome":
        return POINT_UNITS * (
            int(view.bad.health >= codes.DEAD) - int(view.good.health >= codes.DEAD)
        )
    units = battle_point_units(Outcomes.from_records([record(view)]), view.rules)
    return int(units[0])


REWARDS = ("points", "outcome")


SEED_LIMIT = 2**64
"""Run seeds are in ``0..2**64-1`` (RULES 11's streams take them as 64-bit words)."""
BATTLE_LIMIT = 2**63
"""Battle indices are in ``0..2**63-1`` (a battle record holds its index as ``int64``)."""
OPTIONS = ("battle",)
"""The keys ``reset(options=...)`` knows."""


def _whole(value):
    # a Python or numpy integer, not a bool (True is not battle 1) nor a float (1.7)
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_reset(seed, options):
    """Check a reset's ``seed`` and ``options`` before anything changes.

    Raises:
        ValueError: For a seed or a battle index that is not a whole number in
            range (:data:`SEED_LIMIT`, :data:`BATTLE_LIMIT`), options that are
            not a dict, or an unknown option key (a misspelled ``"batle"``).
    """
    if seed is not None and not (_whole(seed) and 0 <= seed < SEED_LIMIT):
        raise ValueError(f"seed must be an integer in 0..2**64-1, got {seed!r}")
    if options is None:
        return
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
    # Other keys are allowed (wrappers and PettingZoo's API test pass options of their
    # own), but one that looks like a misspelled "battle" would pick another battle silently.
    for key in options:
        if key not in OPTIONS and isinstance(key, str):
            close = difflib.get_close_matches(key.lower(), OPTIONS, n=1, cutoff=0.6)
            if close:
                raise ValueError(f"unknown reset option {key!r}: did you mean {close[0]!r}?")
    battle = options.get("battle")
    if battle is not None and not (_whole(battle) and 0 <= battle < BATTLE_LIMIT):
        raise ValueError(f"options['battle'] must be an integer in 0..2**63-1, got {battle!r}")


class Schedule:
    """Which battle a reset plays: the run seed and the battle index.

    ``reset(seed=s)`` starts run ``s`` at battle 0; ``options={"battle": i}``
    picks battle ``i``; a reset without either plays the next battle of the
    run. The first reset without a seed draws the run seed with ``draw``.
    Seeds and options are checked (:func:`check_reset`).
    """

    def __init__(self):
        self.seed = None
        self.next = 0

    def pick(self, seed, options, draw):
        """Return ``(seed, battle)`` of the battle this reset plays."""
        check_reset(seed, options)
        if seed is None and self.next >= BATTLE_LIMIT and (options or {}).get("battle") is None:
            raise ValueError("the run has no battle after 2**63-1: reset with a seed or a battle")
        if seed is not None:
            self.seed, self.next = int(seed), 0
        elif self.seed is None:
            self.seed = int(draw())
        battle = (options or {}).get("battle")
        index = self.next if battle is None else int(battle)
        self.next = index + 1
        return self.seed, index


def configure(env, map_or_name, rules, render_mode, reward):
    """Check and set the settings both environments share (``arena``, ``rules``, ...)."""
    modes = env.metadata["render_modes"]
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be one of {modes}")
    if reward not in REWARDS:
        raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
    env.arena = map_or_name if isinstance(map_or_name, Arena) else get_arena(map_or_name)
    env.rules = DEFAULT_RULES if rules is None else rules
    env.render_mode = render_mode
    env.reward = reward
