"""The numba battle loop and bytecode interpreter of the fast engine.

Arrays in, arrays out: :func:`play_jobs` plays ``individuals x battles`` jobs
(the individuals named by an index array, so that :mod:`.play` plays each
distinct behaviour once),
spread over the cores with ``prange``, each job one battle of one individual,
and writes one row of :data:`OUT_COLUMNS` per job. :func:`play_block` is the
reference engine (:mod:`soldier_deap.engine.reference`) restated on scalars,
in the same order of random draws: placement; DO random-mode draws as the
program reaches them; the good soldier's hit roll, then the bad soldier's.
The SplitMix64 stream of :mod:`soldier_deap.rng` is repeated on ``uint64``.

The named tuples the kernels take (:mod:`.arrays`, built by :mod:`.play` and
:mod:`.lower`): ``prog`` a :class:`~.arrays.ProgramArrays`, ``sel`` a
:class:`~.arrays.SelectorArrays`, ``tab`` a :class:`~.arrays.TableArrays` (the
arena's tables and ``looks bool [n, 8, n]``, ``looks[b, f, g] = sees[f, g, b]``:
the bad soldier's cell is fixed for a battle, so the good soldier's looks at it
read one small block of memory), ``rl`` a :class:`~.arrays.RuleNumbers`.
"""

import math

import numpy as np

from soldier_deap import codes, contexts
from soldier_deap.engine import lower as L
from soldier_deap.engine.jit import njit, njit_inline, njit_parallel, prange

OUT_COLUMNS = ("found", "hits_given", "hits_taken", "steps", "cells", "unseen_shot")
"""Columns of the ``int16 [jobs, 6]`` output of :func:`play_jobs` (``records.Outcomes`` fields)."""

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
MIX1 = np.uint64(0xBF58476D1CE4E5B9)
MIX2 = np.uint64(0x94D049BB133111EB)
S11, S27, S30, S31, S53 = (np.uint64(s) for s in (11, 27, 30, 31, 53))
INV53 = 1.0 / float(1 << 53)
NEVER = -(1 << 40)  # "heard no shot yet": any t minus it is far beyond RECENT_STEPS
NO_CELL = codes.NO_CELL
INJURED = codes.INJURED
DEAD = codes.DEAD
RECENT = codes.RECENT_STEPS


@njit
def mix64(z):
    """SplitMix64 finaliser of a ``uint64`` (as :func:`soldier_deap.rng.mix64`)."""
    z = (z ^ (z >> S30)) * MIX1
    z = (z ^ (z >> S27)) * MIX2
    return z ^ (z >> S31)


@njit
def below(word, n):
    """``((word >> 11) * n) >> 53`` exactly, as :meth:`BattleStream.below`; an ``int``."""
    return np.int64(((word >> S11) * np.uint64(n)) >> S53)


@njit
def uniform(word):
    """``(word >> 11) * 2**-53``, as :meth:`BattleStream.uniform`; a ``float``."""
    return np.float64(word >> S11) * INV53


@njit_inline
def distance(cell_xy, a, b):
    """Euclidean distance of two cells, as ``Arena.distance`` computes it."""
    dx = np.int64(cell_xy[a, 0]) - np.int64(cell_xy[b, 0])
    dy = np.int64(cell_xy[a, 1]) - np.int64(cell_xy[b, 1])
    return math.sqrt(np.float64(dx * dx + dy * dy))


@njit_inline
def hit_probability(rl, d, shooter_injured, target_moving):
    """``Rules.hit_probability`` with its floating-point operations in the same order."""
    p = rl.hit_floor
    v = rl.hit_base - rl.hit_slope * d
    if v > p:  # Python's max(floor, v) keeps the first of equals
        p = v
    if shooter_injured:
        p = p * rl.injured_factor
    if target_moving:
        p = p * rl.moving_factor
    return p


@njit_inline
def stack_top(stk, sstart, slen, s):
    """Top cell of stack ``s`` (ring buffer ``stk[s]``), or -1 when empty."""
    if slen[s] == 0:
        return NO_CELL
    i = sstart[s] + slen[s] - 1
    if i >= stk.shape[1]:  # the ring wraps; no modulo, it costs a division
        i -= stk.shape[1]
    return stk[s, i]


@njit_inline
def stack_push(stk, sstart, slen, s, cell):
    """Push ``cell`` (not -1) onto stack ``s``; a full stack drops its oldest cell."""
    if cell == NO_CELL:
        return
    size = stk.shape[1]
    if slen[s] >= size:
        stk[s, sstart[s]] = cell
        sstart[s] = sstart[s] + 1 if sstart[s] + 1 < size else 0
    else:
        i = sstart[s] + slen[s]
        stk[s, i if i < size else i - size] = cell
        slen[s] += 1


@njit_inline
def select_gene(sel, ind, tab, m, gcell, gface, ghealth, seen, hurt_it, ecell, bcell, bface,
                heard_step, t, n_ihb, n_iwg, genes):  # fmt: skip
    """Gene (0-based within the individual) the selector of ``ind`` picks now (contexts.py)."""
    kind = sel.kind[ind]
    if kind == contexts.SELECT_FIRST:
        return 0
    cell_xy, sees, wall_dist = tab.cell_xy, tab.sees, tab.wall_dist
    good_sees = sees[gface - 1, gcell, bcell]
    recent = t - heard_step <= RECENT
    if kind == contexts.SELECT_ROOM:
        return sel.room_gene[sel.room_start[ind] + gcell]
    if kind == contexts.SELECT_STAGE:
        if good_sees and sees[bface - 1, bcell, gcell]:
            return 0
        if good_sees:
            return 1
        if recent:
            return 2
        return 3 if seen else 4
    m[0] = np.float64(cell_xy[gcell, 0])
    m[1] = np.float64(cell_xy[gcell, 1])
    dims = 2
    if sel.space[ind] == contexts.SPACE_GENERIC:
        dims = 20
        m[2] = np.float64(gface)
        m[3] = 1.0 if ghealth == INJURED else 0.0
        m[4] = 1.0 if good_sees else 0.0
        m[5] = 1.0 if seen else 0.0
        m[6] = 1.0 if hurt_it else 0.0
        m[7] = 1.0 if good_sees and sees[bface - 1, bcell, gcell] else 0.0
        m[8] = 1.0 if recent else 0.0
        m[9] = distance(cell_xy, gcell, ecell) if seen else 0.0
        for r in range(8):
            m[10 + r] = np.float64(wall_dist[gcell, (gface - 1 + r) & 7])
        m[18] = np.float64(n_ihb)
        m[19] = np.float64(n_iwg)
    points, p0, scales, s0 = sel.points, sel.point_start[ind], sel.scales, sel.scale_start[ind]
    best, best_gene = 0.0, 0
    for g in range(genes):
        total = 0.0
        for d in range(dims):
            total += abs(m[d] - points[p0 + g * dims + d]) * scales[s0 + d]
        if g == 0 or total < best:
            best, best_gene = total, g
    return best_gene


@njit
def play_block(prog, sel, tab, rl, seed_mix, who, battles, first, jobs, k, blocks, value_depth,
               counting, icount, out):  # fmt: skip
    """Play jobs ``k, k + blocks, k + 2 * blocks, ...`` below ``jobs``; write their rows of ``out``.

    Job ``j`` is battle ``first + j % battles`` of individual ``who[j // battles]``
    (the reference engine's battle, restated on scalars and arrays); its row
    ``out[j]`` is ``int16 [6]`` (:data:`OUT_COLUMNS`). When ``counting``,
    ``icount int64 [M]`` gains one per executed code row.
    """
    consts, gene_entry, gene_start = prog.consts, prog.gene_entry, prog.gene_start
    code = prog.code.reshape(prog.code.size)  # flat, C order: row pc is code[4 * pc : 4 * pc + 4]
    cell_xy, sees, toward, wall_dist = tab.cell_xy, tab.sees, tab.toward, tab.wall_dist
    ray_cell, step_to, next_step = tab.ray_cell, tab.step_to, tab.next_step
    safe_cell, sneak_step, sneak_hidden = tab.safe_cell, tab.sneak_step, tab.sneak_hidden
    hidden_start, hidden_cells, looks = tab.hidden_start, tab.hidden_cells, tab.looks
    steps = rl.steps
    n = cell_xy.shape[0]
    vstack = np.zeros(value_depth, dtype=np.float64)
    cstack = np.zeros(L.CALL_DEPTH, dtype=np.int64)
    regs = np.zeros(rl.registers, dtype=np.float64)
    stk = np.zeros((2, rl.stack_size), dtype=np.int64)
    sstart = np.zeros(2, dtype=np.int64)
    slen = np.zeros(2, dtype=np.int64)
    m = np.zeros(20, dtype=np.float64)
    visited = np.full(n, -1, dtype=np.int64)  # cells stood on, stamped with the job
    for job in range(k, jobs, blocks):
        ind = who[job // battles]
        index = first + job % battles
        state = mix64(seed_mix + np.uint64(index))
        # placement: the bad soldier's cell (again while it has no hidden cell), its facing,
        # the good soldier's cell among the hidden ones, its facing
        while True:
            state += GOLDEN
            bcell = below(mix64(state), n)
            if hidden_start[bcell + 1] > hidden_start[bcell]:
                break
        state += GOLDEN
        bface = 1 + below(mix64(state), 8)
        h0 = np.int64(hidden_start[bcell])
        state += GOLDEN
        gcell = np.int64(hidden_cells[h0 + below(mix64(state), hidden_start[bcell + 1] - h0)])
        state += GOLDEN
        gface = 1 + below(mix64(state), 8)
        gview = looks[bcell]  # gview[f, g]: the good soldier at g facing f sees the bad one
        ghealth, bhealth = 0, 0
        seen, hurt_it = False, False
        opened, unseen_shot = False, -1  # the first aimed shot of the battle, if it was free
        ecell, last_left, heard_step, bheard = NO_CELL, NO_CELL, NEVER, 0
        regs[:] = 0.0
        sstart[:] = 0
        slen[:] = 0  # ring buffers: stk[s] holds slen[s] cells from sstart[s] on, oldest first
        visited[gcell] = job
        cells = 1
        g0 = gene_start[ind]
        genes = gene_start[ind + 1] - g0
        t = 0
        while t < steps:
            t += 1
            if gview[gface - 1, gcell]:  # the look at the start of the run
                seen = True
                ecell = bcell
                regs[0] = np.float64(cell_xy[bcell, 0])
                regs[1] = np.float64(cell_xy[bcell, 1])
                regs[2] = np.float64(bface)
            gene = 0
            if genes > 1 or sel.kind[ind] != contexts.SELECT_FIRST:
                gene = select_gene(sel, ind, tab, m, gcell, gface, ghealth, seen, hurt_it,
                                   ecell, bcell, bface, heard_step, t, slen[0], slen[1],
                                   genes)  # fmt: skip
            pc = gene_entry[g0 + gene]
            sp, csp, action, acell = 0, 0, -1, NO_CELL
            while action < 0:
                op = code[4 * pc]
                if counting:
                    icount[pc] += 1
                if op == L.CONST:
                    vstack[sp] = consts[code[4 * pc + 1]]
                    sp += 1
                    pc += 1
                elif op == L.JNC or op == L.COND:
                    cond = code[4 * pc + 1]
                    if cond == codes.C_SEES:
                        yes = gview[gface - 1, gcell]
                    elif cond == codes.C_HURT:
                        yes = ghealth == INJURED
                    elif cond == codes.C_SEEN:
                        yes = seen
                    elif cond == codes.C_HURT_IT:
                        yes = hurt_it
                    elif cond == codes.C_WE_SEE:
                        yes = sees[gface - 1, gcell, bcell] and sees[bface - 1, bcell, gcell]
                    elif cond == codes.C_X_GT:
                        yes = cell_xy[gcell, 0] > code[4 * pc + 2]
                    elif cond == codes.C_Y_GT:
                        yes = cell_xy[gcell, 1] > code[4 * pc + 2]
                    elif cond == codes.C_CAN_SNEAK:
                        yes = seen and sneak_hidden[ecell, np.int64(regs[2]) - 1, gcell]
                    else:
                        top = stack_top(
                            stk, sstart, slen, codes.IWG if cond == codes.C_IWG_CLOSE else codes.IHB
                        )
                        yes = top != NO_CELL and distance(cell_xy, gcell, top) < 2.0
                    if op == L.COND:
                        vstack[sp] = 1.0 if yes else 0.0
                        sp += 1
                        pc += 1
                    else:
                        pc = pc + 1 if yes else code[4 * pc + 3]
                elif op == L.JMP:
                    pc = code[4 * pc + 1]
                elif op == L.ACT:
                    action = code[4 * pc + 1]
                elif op == L.END:
                    action = codes.NOTHING
                elif op == L.ADD:
                    sp -= 1
                    vstack[sp - 1] = vstack[sp - 1] + vstack[sp]
                    pc += 1
                elif op == L.SUB:
                    sp -= 1
                    vstack[sp - 1] = vstack[sp - 1] - vstack[sp]
                    pc += 1
                elif op == L.MAX:
                    sp -= 1
                    if vstack[sp] > vstack[sp - 1]:  # Python's max keeps the first of equals
                        vstack[sp - 1] = vstack[sp]
                    pc += 1
                elif op == L.JNGTZ:
                    sp -= 1
                    pc = pc + 1 if vstack[sp] > 0.0 else code[4 * pc + 1]
                elif op == L.JF:
                    sp -= 1
                    pc = pc + 1 if vstack[sp] != 0.0 else code[4 * pc + 1]
                elif op == L.ANDJ or op == L.ORJ:
                    if (vstack[sp - 1] != 0.0) == (op == L.ORJ):
                        pc = code[4 * pc + 1]  # decided: the first value is the result
                    else:
                        sp -= 1
                        pc += 1
                elif op == L.RAND:
                    state += GOLDEN
                    r = below(mix64(state), code[4 * pc + 1])
                    pc = pc + 1 if r == 0 else code[4 * pc + 1 + r]
                elif op == L.CALL:
                    cstack[csp] = pc + 1
                    csp += 1
                    pc = code[4 * pc + 1]
                elif op == L.RET:
                    csp -= 1
                    pc = cstack[csp]
                elif op == L.TURN or op == L.TURN_TO or op == L.TURN_TO_CELL:
                    if op == L.TURN:
                        gface = ((gface + 7 + code[4 * pc + 1]) & 7) + 1
                    else:
                        if op == L.TURN_TO:
                            dest = stack_top(stk, sstart, slen, code[4 * pc + 1])
                        else:
                            sp -= 1
                            dest = np.int64(vstack[sp])
                        if dest != NO_CELL and dest != gcell:
                            gface = np.int64(toward[gcell, dest])
                    v = 0.0
                    if gview[gface - 1, gcell]:  # the look after every turn node
                        # (written twice, not as an inline helper: benchmarks/kernel.py
                        # measured helpers in this loop at up to twice the time)
                        seen = True
                        ecell = bcell
                        regs[0] = np.float64(cell_xy[bcell, 0])
                        regs[1] = np.float64(cell_xy[bcell, 1])
                        regs[2] = np.float64(bface)
                        v = 1.0
                    vstack[sp] = v
                    sp += 1
                    pc += 1
                elif op == L.ACT_CELL:
                    sp -= 1
                    acell = np.int64(vstack[sp])
                    action = codes.MOVE_TO_CELL
                else:
                    v = 0.0  # pushes, pops and the like return 0.0
                    a = code[4 * pc + 1]
                    if op == L.XPOS:
                        v = np.float64(cell_xy[gcell, 0])
                    elif op == L.YPOS:
                        v = np.float64(cell_xy[gcell, 1])
                    elif op == L.DIR:
                        v = np.float64(gface)
                    elif op == L.WALLD:
                        v = np.float64(wall_dist[gcell, (gface - 1 + a) & 7])
                    elif op == L.RECALL:
                        v = regs[a]
                    elif op == L.STORE:
                        sp -= 1
                        v = vstack[sp]
                        regs[a] = v
                    elif op == L.PUSH_MY:
                        stack_push(stk, sstart, slen, codes.IHB, gcell)
                    elif op == L.PUSH_TARGET:
                        cell = np.int64(ray_cell[gcell, (gface - 1 + a) & 7, code[4 * pc + 2]])
                        stack_push(stk, sstart, slen, codes.IWG, cell)
                    elif op == L.PUSH_SAFE:
                        if seen:
                            stack_push(
                                stk, sstart, slen, codes.IWG, np.int64(safe_cell[gcell, ecell])
                            )
                    elif op == L.PUSH_CELL:
                        sp -= 1
                        stack_push(stk, sstart, slen, a, np.int64(vstack[sp]))
                    elif op == L.DIST_TOP or op == L.DIST_CELL:
                        if op == L.DIST_TOP:
                            cell = stack_top(stk, sstart, slen, a)
                        else:
                            sp -= 1
                            cell = np.int64(vstack[sp])
                        if cell != NO_CELL:
                            v = distance(cell_xy, gcell, cell)
                    elif op == L.DIST_ENEMY:
                        if ecell != NO_CELL:
                            v = distance(cell_xy, gcell, ecell)
                    elif op == L.POP:
                        if slen[a] > 0:
                            slen[a] -= 1
                    elif op == L.CELL_MY:
                        v = np.float64(gcell)
                    elif op == L.CELL_ENEMY:
                        v = np.float64(ecell)
                    elif op == L.CELL_SAFE:
                        v = np.float64(safe_cell[gcell, ecell]) if seen else -1.0
                    elif op == L.CELL_TOP:
                        v = np.float64(stack_top(stk, sstart, slen, a))
                    elif op == L.CELL_TARGET:
                        v = np.float64(ray_cell[gcell, (gface - 1 + a) & 7, code[4 * pc + 2]])
                    elif op == L.CLOSE_CELL:
                        sp -= 1
                        cell = np.int64(vstack[sp])
                        if cell != NO_CELL and distance(cell_xy, gcell, cell) < 2.0:
                            v = 1.0
                    elif op == L.NOT:
                        sp -= 1
                        v = 1.0 if vstack[sp] == 0.0 else 0.0
                    elif op == L.GTZ:
                        sp -= 1
                        v = 1.0 if vstack[sp] > 0.0 else 0.0
                    vstack[sp] = v
                    sp += 1
                    pc += 1
            # the move the action makes, judged on the cells at the start of the step
            target = NO_CELL
            if codes.MOVE_FORWARD <= action <= codes.MOVE_RIGHT:
                turn = 0
                if action == codes.MOVE_BACKWARD:
                    turn = 4
                elif action == codes.MOVE_LEFT:
                    turn = 6
                elif action == codes.MOVE_RIGHT:
                    turn = 2
                target = np.int64(step_to[gcell, (gface - 1 + turn) & 7])
            elif action == codes.UNDO_MOVE:
                target = last_left
            elif action >= codes.MOVE_TO_IHB:  # the path actions (SHOOT, NOTHING test no more)
                if action == codes.SNEAK_UP:
                    if seen:  # R2 (regs[2]) is read-only: the enemy's facing as last seen
                        d = np.int64(sneak_step[ecell, np.int64(regs[2]) - 1, gcell])
                        if d > 0:
                            target = np.int64(step_to[gcell, d - 1])
                else:
                    dest = acell
                    if action == codes.MOVE_TO_IHB:
                        dest = stack_top(stk, sstart, slen, codes.IHB)
                    elif action == codes.MOVE_TO_IWG:
                        dest = stack_top(stk, sstart, slen, codes.IWG)
                    if dest != NO_CELL and dest != gcell:
                        target = np.int64(step_to[gcell, next_step[gcell, dest] - 1])
            if target == bcell:
                target = NO_CELL
            moving = target != NO_CELL
            if bheard != 0:
                bface = bheard
            bad_shoots = sees[bface - 1, bcell, gcell]
            good_shoots = action == codes.SHOOT
            good_hit, bad_hit = False, False
            aimed = good_shoots and gview[gface - 1, gcell]
            if not opened and (aimed or bad_shoots):
                opened = True
                if aimed and not bad_shoots:
                    dx = np.int64(cell_xy[gcell, 0]) - np.int64(cell_xy[bcell, 0])
                    dy = np.int64(cell_xy[gcell, 1]) - np.int64(cell_xy[bcell, 1])
                    unseen_shot = dx * dx + dy * dy
            if aimed:
                p = hit_probability(rl, distance(cell_xy, gcell, bcell), ghealth == INJURED, False)
                state += GOLDEN
                good_hit = uniform(mix64(state)) < p
            if bad_shoots:
                p = hit_probability(rl, distance(cell_xy, bcell, gcell), bhealth == INJURED, moving)
                state += GOLDEN
                bad_hit = uniform(mix64(state)) < p
            if good_hit:
                bhealth += 1
                hurt_it = True
            if bad_hit:
                ghealth += 1
            shot_from = gcell
            if moving and ghealth < DEAD:
                last_left = gcell
                gcell = target
                if visited[gcell] != job:
                    visited[gcell] = job
                    cells += 1
            bheard = np.int64(toward[bcell, shot_from]) if good_shoots else 0
            if bad_shoots:
                heard_step = t
            if ghealth >= DEAD or bhealth >= DEAD:
                break
        out[job, 0] = 1 if seen else 0
        out[job, 1] = bhealth
        out[job, 2] = ghealth
        out[job, 3] = t
        out[job, 4] = cells
        out[job, 5] = unseen_shot


@njit_parallel
def play_jobs(prog, sel, tab, rl, seed_mix, who, first, battles, blocks, value_depth,
              counting, icounts, out):  # fmt: skip
    """Play battles ``first .. first + battles - 1`` of individuals ``who`` (``int64 [W]``).

    Job ``j`` is battle ``first + j % battles`` of individual ``who[j // battles]``;
    it writes ``out[j]`` (``int16 [W * battles, 6]``, :data:`OUT_COLUMNS`).
    The jobs are dealt round-robin to ``blocks`` blocks run in parallel, each
    with its own scratch arrays, so results do not depend on ``blocks``. When
    ``counting``, block ``k`` adds its per-row execution counts to
    ``icounts[k]`` (``int64 [blocks, M]``; otherwise any ``[blocks, 1]``).
    """
    jobs = len(who) * battles
    for k in prange(blocks):
        play_block(prog, sel, tab, rl, seed_mix, who, battles, first, jobs, k, blocks,
                   value_depth, counting, icounts[k], out)  # fmt: skip
