"""The reference engine: one battle at a time, in plain Python (RULES sections 4-6, 11).

This module is the readable statement of the battle. Programs are DEAP trees
compiled by ``gp.compile`` into closures (:mod:`soldier_deap.programs.closures`);
the arena's look-up tables answer every question of sight and paths. The fast
engine must agree with this one battle by battle, so the order of random draws
is part of the rules here (``docs/engine.md``):

1. placement: the bad soldier's cell (drawn again while it has no hidden
   cell), its facing, the good soldier's cell among the hidden ones, its facing;
2. in each step, the DO nodes of random mode as the program reaches them;
3. in each step's shoot phase, the good soldier's hit roll, then the bad
   soldier's; a shooter that cannot see its target draws nothing.
"""

from collections import deque

from deap import gp

from soldier_deap import codes, scores
from soldier_deap.programs.closures import ActionTaken
from soldier_deap.records import BattleRecord, Outcomes
from soldier_deap.rng import BattleStream
from soldier_deap.rules import DEFAULT_RULES


class GoodSoldier:
    """The state of the evolved soldier (RULES section 4)."""

    def __init__(self, cell, facing, rules):
        self.cell = cell
        self.facing = facing
        self.health = codes.HEALTHY
        self.seen = False
        self.hurt_it = False
        self.enemy_cell = codes.NO_CELL  # as last seen; R0, R1 hold its x, y
        self.registers = [0.0] * rules.registers
        self.ihb = []  # IHaveBeen, top last
        self.iwg = []  # IWannaGo, top last
        self.last_left = codes.NO_CELL  # the cell left on the last move that happened
        self.heard_step = None  # step it last heard the enemy shoot
        self.heard_direction = 0  # direction towards the shot then, 1..8
        self.visited = {cell}


class BadSoldier:
    """The scripted soldier (RULES section 6): it turns to shots and fires on sight."""

    def __init__(self, cell, facing):
        self.cell = cell
        self.facing = facing
        self.health = codes.HEALTHY
        self.heard_direction = 0  # towards the good soldier's shot of the step before


class Battle:
    """One battle on ``arena`` under ``rules``, with the stream of ``(seed, index)``.

    ``programs`` is a list of compiled programs (one per gene) and ``selector``
    a function of the battle returning the index of the gene to run this step
    (``None``: always the first). Call :meth:`play` once.
    """

    def __init__(self, programs, arena, rules=DEFAULT_RULES, seed=0, index=0, selector=None):
        self.arena = arena
        self.rules = rules
        self.programs = programs
        self.selector = selector
        self.index = index
        self.stream = BattleStream(seed, index)
        self.t = 0
        self.unseen_shot = None  # BattleRecord.unseen_shot, once the fight has opened
        self.adfs = ()
        self.gene = 0
        # SNEAK_UP's distances, for the enemy's cell and facing they were found for
        self._sneak_key, self._sneak_dist = None, {}
        self.good, self.bad = self._place()

    def _place(self):
        arena, stream = self.arena, self.stream
        while True:
            bad_cell = stream.below(arena.n)
            if arena.hidden_start[bad_cell + 1] > arena.hidden_start[bad_cell]:
                break
        bad_facing = 1 + stream.below(8)
        start, stop = arena.hidden_start[bad_cell], arena.hidden_start[bad_cell + 1]
        good_cell = int(arena.hidden_cells[start + stream.below(int(stop - start))])
        good_facing = 1 + stream.below(8)
        return GoodSoldier(good_cell, good_facing, self.rules), BadSoldier(
            int(bad_cell), bad_facing
        )

    # -- what the program's nodes ask (see closures.py) ----------------------

    def good_xy(self):
        """The good soldier's ``(x, y)``."""
        x, y = self.arena.cell_xy[self.good.cell]
        return int(x), int(y)

    def good_sees(self):
        """Whether the good soldier sees the bad one, with its facing as it is now."""
        return bool(self.arena.sees[self.good.facing - 1, self.good.cell, self.bad.cell])

    def bad_sees(self):
        """Whether the bad soldier sees the good one."""
        return bool(self.arena.sees[self.bad.facing - 1, self.bad.cell, self.good.cell])

    def look(self):
        """The good soldier looks: on seeing the enemy it remembers it in R0..R2."""
        if not self.good_sees():
            return False
        good, bad = self.good, self.bad
        good.seen = True
        good.enemy_cell = bad.cell
        x, y = self.arena.cell_xy[bad.cell]
        good.registers[0] = float(x)
        good.registers[1] = float(y)
        good.registers[2] = float(bad.facing)
        return True

    def turn(self, eighths):
        """Turn by ``eighths`` clockwise, look, and return 1.0 if it now sees the enemy."""
        self.good.facing = codes.turn(self.good.facing, eighths)
        return 1.0 if self.look() else 0.0

    def turn_to(self, cell):
        """Face ``cell`` (no turn for no cell or its own), look, return 1.0 if it sees."""
        if cell != codes.NO_CELL and cell != self.good.cell:
            self.good.facing = int(self.arena.toward[self.good.cell, cell])
        return 1.0 if self.look() else 0.0

    def wall_distance(self, relative):
        """Floor cells before the wall in the relative direction ``relative``."""
        direction = codes.turn(self.good.facing, relative)
        return int(self.arena.wall_dist[self.good.cell, direction - 1])

    def target_cell(self, relative, distance):
        """The cell ``distance`` along the ray in ``relative``, stopped before a wall."""
        direction = codes.turn(self.good.facing, relative)
        return int(self.arena.ray_cell[self.good.cell, direction - 1, distance])

    def safe_cell(self):
        """PUSH_SAFE_POSITION's cell, or no cell if never seen or none is safe."""
        if not self.good.seen:
            return codes.NO_CELL
        return int(self.arena.safe_cell[self.good.cell, self.good.enemy_cell])

    def sneak_direction(self):
        """SNEAK_UP's direction (1..8), or 0 for no step (``docs/programs.md``).

        A first step of a shortest path of legal moves to the enemy's cell as last seen
        whose cells, but mine and its, it does not see from there with its facing as
        last seen (``R2``); the lowest direction among equals. Where there is no such
        path, MOVE_TO(ENEMY_POSITION)'s step. No step before the enemy is seen.
        """
        if self.good.enemy_cell == codes.NO_CELL:
            return 0
        direction = self.hidden_direction()
        if direction == 0:
            direction = int(self.arena.next_step[self.good.cell, self.good.enemy_cell])
        return direction

    def can_sneak_up(self):
        """I_CAN_SNEAK_UP: the enemy was seen and SNEAK_UP's step begins a hidden path."""
        return self.good.enemy_cell != codes.NO_CELL and self.hidden_direction() != 0

    def hidden_direction(self):
        """The first step (1..8) of SNEAK_UP's hidden path, 0 where there is none.

        Call it only once the enemy has been seen.
        """
        good, arena = self.good, self.arena
        enemy = good.enemy_cell
        facing = int(good.registers[2])
        key = (enemy, facing)
        if self._sneak_key != key:
            # distances from the enemy's cell through the cells it does not see
            # (a move is legal both ways, so they are distances to it as well)
            dist, queue = {enemy: 0}, deque([enemy])
            while queue:
                c = queue.popleft()
                for d in range(8):
                    nb = int(arena.step_to[c, d])
                    if nb >= 0 and nb not in dist and not arena.sees[facing - 1, enemy, nb]:
                        dist[nb] = dist[c] + 1
                        queue.append(nb)
            self._sneak_key, self._sneak_dist = key, dist
        best, direction = None, 0
        for d in range(1, 9):
            nb = int(arena.step_to[good.cell, d - 1])
            if nb >= 0 and nb in self._sneak_dist and (best is None or self._sneak_dist[nb] < best):
                best, direction = self._sneak_dist[nb], d
        return direction

    def enemy_last_seen(self):
        """The enemy's cell when last seen, or no cell."""
        return self.good.enemy_cell

    def push(self, stack, cell):
        """Push ``cell`` (not no cell); a full stack drops its oldest cell."""
        if cell == codes.NO_CELL:
            return
        if len(stack) >= self.rules.stack_size:
            del stack[0]
        stack.append(cell)

    @staticmethod
    def top(stack):
        """The top cell of a stack, or no cell when it is empty."""
        return stack[-1] if stack else codes.NO_CELL

    def distance_to(self, cell):
        """Euclidean distance from the good soldier to ``cell``; 0.0 for no cell."""
        if cell == codes.NO_CELL:
            return 0.0
        return self.arena.distance(self.good.cell, cell)

    def close(self, cell):
        """Whether ``cell`` is at distance < 2 (standing on it included)."""
        return cell != codes.NO_CELL and self.distance_to(cell) < 2.0

    # -- a step ----------------------------------------------------------------

    def _good_decides(self):
        """Run the program once; return ``(action, target cell of the typed MOVE_TO)``."""
        self.look()
        self.gene = self.selector(self) if self.selector is not None else 0
        try:
            self.programs[self.gene](self)
        except ActionTaken as taken:
            return taken.action, taken.cell
        return codes.NOTHING, codes.NO_CELL

    def _move_target(self, action, cell):
        """Return the cell a move action goes to, or no cell if it is no legal move.

        Legality is judged on the cells at the start of the step.
        """
        good, arena = self.good, self.arena
        if action in codes.MOVE_TURNS:
            direction = codes.turn(good.facing, codes.MOVE_TURNS[action])
            target = int(arena.step_to[good.cell, direction - 1])
        elif action == codes.UNDO_MOVE:
            target = good.last_left
        elif action in (codes.MOVE_TO_IHB, codes.MOVE_TO_IWG, codes.MOVE_TO_CELL):
            if action == codes.MOVE_TO_IHB:
                cell = self.top(good.ihb)
            elif action == codes.MOVE_TO_IWG:
                cell = self.top(good.iwg)
            if cell == codes.NO_CELL or cell == good.cell:
                return codes.NO_CELL
            direction = int(arena.next_step[good.cell, cell])
            target = int(arena.step_to[good.cell, direction - 1])
        elif action == codes.SNEAK_UP:
            direction = self.sneak_direction()
            if direction == 0:
                return codes.NO_CELL
            target = int(arena.step_to[good.cell, direction - 1])
        else:
            return codes.NO_CELL
        if target == self.bad.cell:
            return codes.NO_CELL
        return target

    def _hit(self, shooter_cell, target_cell, shooter_injured, target_moving):
        """Draw one hit roll; return ``(hit, p)``, ``p`` the hit probability."""
        p = self.rules.hit_probability(
            self.arena.distance(shooter_cell, target_cell), shooter_injured, target_moving
        )
        return self.stream.uniform() < p, p

    def shots(self, good_aims, bad_aims, good_moving, bad_moving):
        """Resolve a step's shots at once (RULES 5, step 2); return ``(hit, p, hit, p)``.

        A soldier *aims* when it shoots at a target it sees; each aiming
        soldier draws one hit roll, the good soldier's first, and a hit costs
        the target one health. Returns the good soldier's hit and its
        probability (``None`` without a roll), then the bad soldier's. The
        PettingZoo environment, whose two soldiers both act, resolves its
        shots here too.
        """
        good, bad = self.good, self.bad
        good_hit = bad_hit = False
        good_p = bad_p = None
        if good_aims:
            good_hit, good_p = self._hit(
                good.cell, bad.cell, good.health == codes.INJURED, bad_moving
            )
        if bad_aims:
            bad_hit, bad_p = self._hit(
                bad.cell, good.cell, bad.health == codes.INJURED, good_moving
            )
        if good_hit:
            bad.health += 1
        if bad_hit:
            good.health += 1
        return good_hit, good_p, bad_hit, bad_p

    def note_opening(self, good_aimed, bad_aimed):
        """Keep how the fight opened (``BattleRecord.unseen_shot``), on this step's aimed shots.

        Call it once a step, before the moves: the first step with an aimed shot
        opens the fight, a free one (the squared distance kept) when only the
        good soldier's shot was aimed.
        """
        if self.unseen_shot is not None or not (good_aimed or bad_aimed):
            return
        (gx, gy), (bx, by) = self.arena.cell_xy[self.good.cell], self.arena.cell_xy[self.bad.cell]
        free = good_aimed and not bad_aimed
        self.unseen_shot = int(gx - bx) ** 2 + int(gy - by) ** 2 if free else -1

    @staticmethod
    def move(soldier, target):
        """Make a living soldier's legal move (RULES 5, step 3); return whether it moved.

        ``target`` is the cell :meth:`_move_target` judged legal at the start
        of the step, or no cell.
        """
        if target == codes.NO_CELL or soldier.health >= codes.DEAD:
            return False
        soldier.last_left = soldier.cell
        soldier.cell = target
        soldier.visited.add(target)
        return True

    def step(self, events=True):
        """Play step ``self.t + 1``; return its events as a dict (``None`` if not ``events``).

        Building the event dict is most of a step's cost in this engine, so
        :meth:`play` asks for it only when it keeps a trajectory.
        """
        self.t += 1
        good, bad, arena = self.good, self.bad, self.arena
        # 1. decide, both on the state at the start of the step
        action, cell = self._good_decides()
        target = self._move_target(action, cell)
        good_moving = target != codes.NO_CELL
        if bad.heard_direction:
            bad.facing = bad.heard_direction
        bad_shoots = bool(arena.sees[bad.facing - 1, bad.cell, good.cell])
        good_shoots = action == codes.SHOOT
        # 2. shoot: both shots at once, good's roll first
        good_aimed = good_shoots and self.good_sees()
        self.note_opening(good_aimed, bad_shoots)
        good_hit, good_p, bad_hit, bad_p = self.shots(good_aimed, bad_shoots, good_moving, False)
        good.hurt_it = good.hurt_it or good_hit
        # 3. move
        shot_from = good.cell
        moved = self.move(good, target)
        # 4. hear
        bad.heard_direction = int(arena.toward[bad.cell, shot_from]) if good_shoots else 0
        if bad_shoots:
            good.heard_step = self.t
            good.heard_direction = int(arena.toward[good.cell, bad.cell])
        if not events:
            return None
        return {
            "step": self.t,
            "gene": self.gene,
            "action": codes.ACTION_NAMES[action],
            "moved": moved,
            "good_shot": good_shoots,
            "bad_shot": bad_shoots,
            "good_hit": good_hit,
            "bad_hit": bad_hit,
            # the good soldier's shot was at a target it saw (a roll was drawn)
            "good_aimed": good_aimed,
            "good_p": good_p,  # hit probability of each roll, None without one
            "bad_p": bad_p,
            **self.snapshot(),
        }

    def snapshot(self):
        """The state of both soldiers now, JSON-ready (see ``docs/replays.md``).

        ``good``/``bad`` are ``[x, y, facing, health]``; ``ihb``/``iwg`` the
        stack sizes and ``ihb_cells``/``iwg_cells`` their cells as ``[x, y]``,
        bottom first; ``good_sees``/``bad_sees`` who sees whom with the facings
        now; ``seen``/``hurt_it`` what the good soldier remembers; ``registers``
        its registers R0.. as floats.
        """
        good, bad = self.good, self.bad
        gx, gy = self.good_xy()
        bx, by = (int(v) for v in self.arena.cell_xy[bad.cell])
        cell_xy = self.arena.cell_xy
        return {
            "good": [gx, gy, good.facing, good.health],
            "bad": [bx, by, bad.facing, bad.health],
            "ihb": len(good.ihb),
            "iwg": len(good.iwg),
            "ihb_cells": [[int(cell_xy[c, 0]), int(cell_xy[c, 1])] for c in good.ihb],
            "iwg_cells": [[int(cell_xy[c, 0]), int(cell_xy[c, 1])] for c in good.iwg],
            "good_sees": self.good_sees(),
            "bad_sees": self.bad_sees(),
            "seen": good.seen,
            "hurt_it": good.hurt_it,
            "registers": [float(r) for r in good.registers],
        }

    def play(self, trajectory=False):
        """Play the battle to its end and return its :class:`BattleRecord`."""
        events = [{"step": 0, **self.snapshot()}] if trajectory else None
        while self.t < self.rules.steps:
            event = self.step(events=trajectory)
            if trajectory:
                events.append(event)
            if self.good.health >= codes.DEAD or self.bad.health >= codes.DEAD:
                break
        return self.record(events)

    def record(self, trajectory=None):
        """The :class:`BattleRecord` of the battle so far (RULES 8), from the good side."""
        good, bad = self.good, self.bad
        return BattleRecord(
            battle=self.index,
            found=good.seen,
            hits_given=bad.health,
            hits_taken=good.health,
            win=bad.health >= codes.DEAD,
            loss=good.health >= codes.DEAD,
            steps=self.t,
            cells=len(good.visited),
            unseen_shot=-1 if self.unseen_shot is None else self.unseen_shot,
            trajectory=trajectory,
        )


def compile_program(tree, pset):
    """Compile a program tree of ``pset`` into a callable of a :class:`Battle`."""
    return gp.compile(tree, pset)


def play_reference(
    trees,
    pset,
    arena,
    rules=DEFAULT_RULES,
    seed=0,
    battles=1000,
    selector=None,
    trajectory=False,
):
    """Play battles of one behaviour with the reference engine.

    ``trees`` is one program tree or a list of them (the genes of a contextual
    individual, with ``selector`` choosing one each step). ``battles`` is a
    count (battles ``0..battles-1``) or an iterable of battle indices.
    Returns a list of :class:`BattleRecord`, one per battle, in order.
    """
    if isinstance(trees, gp.PrimitiveTree):
        trees = [trees]
    programs = [compile_program(tree, pset) for tree in trees]
    indices = range(battles) if isinstance(battles, int) else battles
    return [
        Battle(programs, arena, rules, seed, int(i), selector).play(trajectory) for i in indices
    ]


def outcomes_reference(
    trees, pset, arena, rules=DEFAULT_RULES, seed=0, battles=1000, selector=None
):
    """:func:`play_reference`'s battles as one ``records.Outcomes`` (a row a battle).

    The same arguments; what the fast engine's ``engine.play.play`` returns
    for the same battles, so callers compare or tally either alike.
    """
    return Outcomes.from_records(play_reference(trees, pset, arena, rules, seed, battles, selector))


def tally_reference(trees, pset, arena, rules=DEFAULT_RULES, seed=0, battles=1000, selector=None):
    """:func:`play_reference`'s battles counted: a ``scores.Tally``, as ``engine.play.tally``."""
    return scores.Tally.from_outcomes(
        outcomes_reference(trees, pset, arena, rules, seed, battles, selector), rules
    )
