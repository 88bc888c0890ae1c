"""A Gymnasium environment: the agent is the good soldier, against the scripted bad one.

Each :meth:`SoldierEnv.step` is one battle step played by the reference
engine's own :meth:`Battle.step <soldier_deap.engine.reference.Battle.step>`
(placement, the bad soldier's script, shooting, moving, hearing, and the
battle's random stream all come from it); the agent's action fills the good
soldier's program slot (``docs/environments.md``).
"""

from soldier_deap import codes
from soldier_deap.engine.reference import Battle
from soldier_deap.envs import core, render

gym = core.require("gymnasium")


class SoldierEnv(gym.Env):
    """The good soldier's battle as a Gymnasium environment.

    Args:
        map: The map: a shipped name, a path, a :class:`~soldier_deap.arena.Map`
            or an :class:`~soldier_deap.arena.Arena`.
        rules: The :class:`~soldier_deap.rules.Rules` (``None``: the defaults).
        render_mode: ``None``, ``"ansi"`` (``str``) or ``"rgb_array"``
            (``uint8 [336, 336, 3]``).
        reward: ``"points"`` (the point-system increments of RULES 8, so an
            episode's return is the battle's points) or ``"outcome"`` (+1 when
            the bad soldier dies, -1 when the good soldier dies, in that step).

    Spaces:
        action_space: ``MultiDiscrete([8, 2, 10])`` = ``(turn, look_round, act)``;
            see :func:`soldier_deap.envs.core.action_program`.
        observation_space: a ``Dict``; see :func:`soldier_deap.envs.core.observe`.

    A reset picks the battle: ``reset(seed=s)`` plays battle 0 of run ``s``,
    ``options={"battle": i}`` battle ``i``, and a plain ``reset()`` the next
    battle of the run; the battle's stream is ``rng.BattleStream(s, i)``, so
    an episode is the battle the engines play for that seed and index.
    ``terminated`` when a soldier dies, ``truncated`` after ``rules.steps``
    steps with both alive. ``info``: ``seed``, ``battle``; after a step also
    ``event`` (the engine's event of the step, its ``gene`` the program's when
    :meth:`program_action` chose the action) and ``act`` (the act's name);
    at the end ``record`` (the :class:`~soldier_deap.records.BattleRecord`).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}

    def __init__(self, map="paper", rules=None, render_mode=None, reward="points"):
        core.configure(self, map, rules, render_mode, reward)
        self.action_space = core.action_space()
        self.observation_space = core.observation_space(self.rules)
        self.battle = None
        self._schedule = core.Schedule()
        self._gene = None
        self._score = 0

    @property
    def done(self):
        """Whether the battle has ended (or no battle was reset yet)."""
        b = self.battle
        return b is None or self._ended() or b.t >= self.rules.steps

    def _ended(self):
        return self.battle.good.health >= codes.DEAD or self.battle.bad.health >= codes.DEAD

    def reset(self, *, seed=None, options=None):
        """Start a battle; return ``(observation, info)`` (see the class doc).

        Raises ``ValueError`` for a seed or options out of range or unknown
        (:func:`soldier_deap.envs.core.check_reset`), before anything changes.
        """
        core.check_reset(seed, options)
        super().reset(seed=seed)
        run, index = self._schedule.pick(seed, options, lambda: self.np_random.integers(2**63))
        self.battle = Battle([core.action_program(core.NOOP)], self.arena, self.rules, run, index)
        self._gene, self._score = None, 0
        return core.observe(self.battle), {"seed": run, "battle": index}

    def step(self, action):
        """Play one battle step.

        Args:
            action: ``int64 [3]``, ``(turn, look_round, act)`` (any int array-like).

        Returns:
            ``(observation, reward, terminated, truncated, info)``: the
            observation dict, the reward (``float``), and the info of the class doc.

        Raises:
            ValueError: On an action outside the action space.
            RuntimeError: When the battle is over or was not reset.
        """
        if self.done:
            raise RuntimeError("the battle is over (or not started): call reset()")
        action = core.check_action(action, self.action_space)
        b = self.battle
        b.programs, b.selector = [core.action_program(action)], None
        event = b.step()
        if self._gene is not None:
            event["gene"], self._gene = self._gene, None
        terminated = self._ended()
        truncated = not terminated and b.t >= self.rules.steps
        score = core.score_units(b, self.reward)
        reward, self._score = (score - self._score) / core.POINT_UNITS, score
        info = {"seed": self._schedule.seed, "battle": b.index, "event": event}
        info["act"] = core.ACT_NAMES[int(action[2])]
        if terminated or truncated:
            info["record"] = core.record(b)
        return core.observe(b), float(reward), terminated, truncated, info

    def program_action(self, policy, agent="good"):
        """Run ``policy``'s program for this step on the battle; return the action.

        The program runs on this environment's own battle and stream, as the
        engine runs it (looks, turns, DO draws, stacks and registers), so pass
        the returned action to the next :meth:`step`, and call this once a step.
        ``policy`` is a :class:`~soldier_deap.envs.policies.ProgramPolicy`.
        """
        if agent != "good":
            raise ValueError("SoldierEnv has one agent, 'good'")
        if self.done:
            raise RuntimeError("the battle is over (or not started): call reset()")
        programs, selector = policy.compiled(self.arena, self.rules)
        action, self._gene = core.run_program(self.battle, programs, selector)
        return action

    def observe(self, agent="good"):
        """Return the good soldier's observation now (``agent`` must be ``"good"``)."""
        if agent != "good":
            raise ValueError("SoldierEnv has one agent, 'good'")
        return core.observe(self.battle)

    def render(self):
        """Return the picture of the battle now in ``render_mode`` (``None`` without one)."""
        if self.render_mode is None or self.battle is None:
            return None
        if self.render_mode == "ansi":
            return render.render_ansi(self.battle, ("good",))
        return render.render_rgb(self.battle, ("good",))
