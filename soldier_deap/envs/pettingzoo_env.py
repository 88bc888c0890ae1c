"""A PettingZoo ``ParallelEnv``: agents ``"good"`` and ``"bad"``, both controlled externally.

Both soldiers have the good soldier's senses and memory (RULES 4) and the same
action space; the bad soldier may move too. A step follows RULES 5 for both:
they decide on the state at the start of the step (each one's looks see the
other's facing as it was then), both shots are resolved at once (the good
soldier's hit roll first), then the living soldiers make their legal moves,
then each hears the other's shot. With :class:`ScriptPolicy` driving ``"bad"``,
an episode is the engine's battle (``docs/environments.md``).
"""

import functools

import numpy as np

from soldier_deap import codes
from soldier_deap.engine.reference import Battle, GoodSoldier
from soldier_deap.envs import core, render

ParallelEnv = core.require("pettingzoo").ParallelEnv


class SoldierParallelEnv(ParallelEnv):
    """Two externally controlled soldiers in one battle (PettingZoo parallel API).

    Args:
        map, rules, render_mode, reward: As for :class:`~soldier_deap.envs.SoldierEnv`;
            each agent's reward is from its own side (its points: its cells,
            its finding the enemy, its hits given and taken, its win and loss).

    Placement, seeds and battles are those of ``SoldierEnv`` (the bad soldier is
    placed where the engine places it). Two moves into one cell both fail
    (neither soldier is moving), and a move into the other's cell at the start
    of the step is illegal, as in RULES 5. An agent left out of ``actions``
    does nothing. Both agents finish together, when a soldier dies or after
    ``rules.steps`` steps.
    """

    metadata = {
        "name": "soldier_v0",
        "render_modes": ["ansi", "rgb_array"],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(self, map="paper", rules=None, render_mode=None, reward="points"):
        core.configure(self, map, rules, render_mode, reward)
        self.possible_agents = ["good", "bad"]
        self.agents = []
        self.battle = None
        self._views = {}
        self._schedule = core.Schedule()
        self._scores = {}
        self._observation_spaces = {
            a: core.observation_space(self.rules) for a in self.possible_agents
        }
        self._action_spaces = {a: core.action_space() for a in self.possible_agents}

    def observation_space(self, agent):
        """The ``Dict`` observation space of ``agent`` (the same object each call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent):
        """``MultiDiscrete([8, 2, 10])`` of ``agent`` (the same object each call)."""
        return self._action_spaces[agent]

    def reset(self, seed=None, options=None):
        """Start a battle; return ``(observations, infos)`` keyed by agent."""
        draw = functools.partial(np.random.default_rng().integers, 2**63)
        run, index = self._schedule.pick(seed, options, draw)
        b = Battle([core.action_program(core.NOOP)], self.arena, self.rules, run, index)
        b.bad = GoodSoldier(b.bad.cell, b.bad.facing, self.rules)
        self.battle = b
        self._views = {"good": b, "bad": core.mirror(b)}
        self.agents = list(self.possible_agents)
        self._scores = dict.fromkeys(self.agents, 0)
        info = {"seed": run, "battle": index}
        return {a: self.observe(a) for a in self.agents}, {a: dict(info) for a in self.agents}

    def observe(self, agent):
        """Return ``agent``'s observation now (see :func:`soldier_deap.envs.core.observe`)."""
        return core.observe(self._views[agent])

    def _decide(self, agent, action):
        view = self._views[agent]
        view.t = self.battle.t
        view.programs, view.selector = [core.action_program(action)], None
        action, cell = view._good_decides()
        return action, view._move_target(action, cell)

    def step(self, actions):
        """Play one battle step.

        Args:
            actions: Agent name -> action (``int64 [3]``, ``(turn, look_round,
                act)``); a missing agent does nothing.

        Returns:
            ``(observations, rewards, terminations, truncations, infos)``, each
            a dict keyed by the agents alive before the step (rewards
            ``float``). ``infos[agent]["event"]`` is the step's event (shared),
            and ``infos[agent]["record"]`` the agent's record at the end.

        Raises:
            ValueError: On an action outside the action space, or for an agent
                that is not in the battle.
            RuntimeError: When the battle is over or was not reset.
        """
        if not self.agents:
            raise RuntimeError("the battle is over (or not started): call reset()")
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict of agent -> action, got {actions!r}")
        unknown = sorted(map(repr, set(actions) - set(self.agents)))
        if unknown:  # a misspelled agent would otherwise do nothing, silently
            raise ValueError(f"no agent {', '.join(unknown)} (agents: {self.agents})")
        chosen = {
            a: core.check_action(actions.get(a, core.NOOP), self._action_spaces[a])
            for a in self.agents
        }
        b, arena = self.battle, self.arena
        b.t += 1
        good, bad = b.good, b.bad
        good_start = good.facing
        good_action, good_target = self._decide("good", chosen["good"])
        good_turned, good.facing = good.facing, good_start  # bad decides on the start state
        bad_action, bad_target = self._decide("bad", chosen["bad"])
        good.facing = good_turned
        if good_target == bad_target != codes.NO_CELL:
            good_target = bad_target = codes.NO_CELL
        good_shoots, bad_shoots = good_action == codes.SHOOT, bad_action == codes.SHOOT
        # the engine's own shots and moves (reference.Battle), for two soldiers that both act
        good_aimed, bad_aimed = good_shoots and b.good_sees(), bad_shoots and b.bad_sees()
        b.note_opening(good_aimed, bad_aimed)
        good_hit, good_p, bad_hit, bad_p = b.shots(
            good_aimed, bad_aimed, good_target != codes.NO_CELL, bad_target != codes.NO_CELL
        )
        good.hurt_it = good.hurt_it or good_hit
        bad.hurt_it = bad.hurt_it or bad_hit
        shot_from = {"good": good.cell, "bad": bad.cell}
        moved = {"good": b.move(good, good_target), "bad": b.move(bad, bad_target)}
        for listener, shooter, shoots in (
            ("bad", "good", good_shoots),
            ("good", "bad", bad_shoots),
        ):
            if shoots:
                me = self._views[listener].good
                me.heard_step = b.t
                me.heard_direction = int(arena.toward[me.cell, shot_from[shooter]])
        event = {
            "step": b.t,
            "action": {
                "good": codes.ACTION_NAMES[good_action],
                "bad": codes.ACTION_NAMES[bad_action],
            },
            "moved": moved,
            "good_shot": good_shoots,
            "bad_shot": bad_shoots,
            "good_hit": good_hit,
            "bad_hit": bad_hit,
            "good_p": good_p,  # the hit probability of each roll drawn, else None
            "bad_p": bad_p,
            **b.snapshot(),
        }
        return self._results(event)

    def _results(self, event):
        b = self.battle
        terminated = b.good.health >= codes.DEAD or b.bad.health >= codes.DEAD
        truncated = not terminated and b.t >= self.rules.steps
        observations, rewards, infos = {}, {}, {}
        for agent in self.agents:
            view = self._views[agent]
            view.t = b.t
            score = core.score_units(view, self.reward)
            rewards[agent] = (score - self._scores[agent]) / core.POINT_UNITS
            self._scores[agent] = score
            observations[agent] = core.observe(view)
            infos[agent] = {"seed": self._schedule.seed, "battle": b.index, "event": event}
            if terminated or truncated:
                infos[agent]["record"] = core.record(view)
        agents = self.agents
        if terminated or truncated:
            self.agents = []
        terminations = dict.fromkeys(agents, terminated)
        truncations = dict.fromkeys(agents, truncated)
        return observations, rewards, terminations, truncations, infos

    def program_action(self, policy, agent="good"):
        """Run ``policy``'s program for ``agent`` on the battle; return its action.

        As :meth:`SoldierEnv.program_action <soldier_deap.envs.SoldierEnv.program_action>`;
        for ``"bad"`` the program drives the bad soldier (its senses and memory).
        """
        if agent not in self.agents:
            raise ValueError(f"no live agent {agent!r} (live: {self.agents})")
        view = self._views[agent]
        view.t = self.battle.t
        programs, selector = policy.compiled(self.arena, self.rules)
        return core.run_program(view, programs, selector)[0]

    def render(self):
        """Return the picture of the battle now in ``render_mode`` (``None`` without one)."""
        if self.render_mode is None or self.battle is None:
            return None
        if self.render_mode == "ansi":
            return render.render_ansi(self.battle, ("good", "bad"))
        return render.render_rgb(self.battle, ("good", "bad"))

    def close(self):
        """Nothing to release."""


def parallel_env(**kwargs):
    """Return a :class:`SoldierParallelEnv` (PettingZoo's factory convention)."""
    return SoldierParallelEnv(**kwargs)
