"""Standard environment interfaces for the soldier battle (``docs/environments.md``).

An optional extra: ``pip install -e '.[env]'`` (in the clone) installs Gymnasium and
PettingZoo. Importing this package never fails; the names below are loaded on
first use and, without the extra, raise an ``ImportError`` that says how to
install it.

- :class:`SoldierEnv` (Gymnasium, ``gymnasium.make("soldier_deap/Soldier-v0")``
  after importing this package): the agent is the good soldier against the
  scripted bad soldier.
- :class:`SoldierParallelEnv` (PettingZoo ``ParallelEnv``; also
  :func:`parallel_env`): agents ``"good"`` and ``"bad"``, both external.
- :class:`ProgramPolicy`: an evolved behaviour driving a soldier of either
  environment; :class:`ScriptPolicy`: the bad soldier's script as a policy.
"""

import importlib

_LAZY = {
    "SoldierEnv": "soldier_deap.envs.gym_env",
    "SoldierParallelEnv": "soldier_deap.envs.pettingzoo_env",
    "parallel_env": "soldier_deap.envs.pettingzoo_env",
    "ProgramPolicy": "soldier_deap.envs.policies",
    "ScriptPolicy": "soldier_deap.envs.policies",
}

ENV_ID = "soldier_deap/Soldier-v0"
"""The Gymnasium id of :class:`SoldierEnv`, registered when this package is imported."""

__all__ = ["ENV_ID", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _register():
    try:
        import gymnasium
    except ImportError:  # the extra is missing: SoldierEnv says how to install it
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="soldier_deap.envs.gym_env:SoldierEnv")


_register()
