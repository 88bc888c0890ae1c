"""Policies for the environments: evolved behaviours, and the bad soldier's script.

A program cannot be a function of an observation: it reads the whole battle,
and turns and looks while it runs. :class:`ProgramPolicy` therefore runs on
the environment's own battle (``policy.act(env)``, which calls
``env.unwrapped.program_action``), and returns the action of this step.
"""

import os

import numpy as np
from deap import gp

from soldier_deap.engine.reference import compile_program
from soldier_deap.envs import core
from soldier_deap.programs.files import Behaviour, load_behaviour
from soldier_deap.rules import DEFAULT_RULES


class ProgramPolicy:
    """An evolved behaviour (one program or a contextual individual) as a policy.

    Args:
        behaviour: A :class:`~soldier_deap.programs.files.Behaviour`, a behaviour
            file's path or a shipped example's name (``"scout"``), or a program
            tree (``gp.PrimitiveTree``, with ``set_name``).
        set_name: The primitive set of a tree, or the set to load a file with.
        rules: The rules to load a file with; the environment's rules must be
            the same (they fix the registers and stacks the program uses).
    """

    def __init__(self, behaviour, set_name=None, rules=DEFAULT_RULES):
        if isinstance(behaviour, gp.PrimitiveTree):
            if set_name is None:
                raise ValueError("a program tree needs its set_name ('plain', 'stack', 'typed')")
            behaviour = Behaviour(set_name, [behaviour], "<tree>", [])
        elif isinstance(behaviour, (str, os.PathLike)):
            behaviour = load_behaviour(behaviour, set_name, rules)
        self.behaviour = behaviour
        self._compiled = {}

    def compiled(self, arena, rules):
        """Return ``(programs, selector)`` of the behaviour on ``arena`` (cached)."""
        key = (arena.key, arena.map.name, rules)
        if key not in self._compiled:
            trees, selector = self.behaviour.for_arena(arena, rules)
            pset = self.behaviour.pset(rules)
            self._compiled[key] = [compile_program(t, pset) for t in trees], selector
        return self._compiled[key]

    def act(self, env, agent="good"):
        """Run the program for ``agent`` in ``env``'s battle; return the action (``int64 [3]``)."""
        return env.unwrapped.program_action(self, agent)

    def __repr__(self):
        return f"ProgramPolicy({self.behaviour.source!r}, set {self.behaviour.set_name!r})"


class ScriptPolicy:
    """The bad soldier's script (RULES 6) as a function of an observation.

    If it heard the enemy shoot in the step before, it turns towards the shot;
    then it shoots if it would see the enemy, else it does nothing; it never
    moves. In :class:`~soldier_deap.envs.SoldierParallelEnv`, ``"bad"`` driven
    by this policy plays exactly as the engine's bad soldier.
    """

    def __call__(self, observation):
        """Return the script's action (``int64 [3]``) for an observation of either env."""
        heard = int(observation["heard"])
        turn = heard - 1 if heard else 0
        act = core.SHOOT if observation["sight"][turn] else core.NOTHING
        return np.array([turn, 0, act], dtype=np.int64)

    def act(self, env, agent="bad"):
        """The action for ``agent`` from ``env``'s current observation of it."""
        return self(env.unwrapped.observe(agent))
