"""The environments refuse bad actions, seeds and options as Gymnasium's own spaces do."""

import numpy as np
import pytest

from soldier_deap.envs import SoldierEnv, SoldierParallelEnv


@pytest.fixture(scope="module")
def env():
    return SoldierEnv()


@pytest.mark.parametrize(
    "action",
    [
        [0.9, 0, 1.9],  # floats are not truncated into an action (1.9 would shoot)
        np.array([0.0, 0.0, 1.0]),
        ["1", "0", "1"],
        "101",
        [2**63, 0, 0],
        [2**64, 0, 0],
        [0, 0, 10],
        [-1, 0, 0],
        [0, 0],
        [[0, 0, 1]],
        None,
    ],
)
def test_an_action_outside_the_space_is_refused(env, action):
    env.reset(seed=1)
    with pytest.raises(ValueError, match="is not in MultiDiscrete"):
        env.step(action)
    assert env.battle.t == 0  # nothing was played


@pytest.mark.parametrize("action", [[0, 0, 1], (7, 1, 9), np.array([3, 0, 2], dtype=np.int8)])
def test_integer_actions_of_any_integer_type_play(env, action):
    env.reset(seed=1)
    env.step(action)
    assert env.battle.t == 1


@pytest.mark.parametrize(
    ("seed", "options", "message"),
    [
        (2**64, None, "seed must be an integer in 0..2\\*\\*64-1, got 18446744073709551616"),
        (-1, None, "seed must be an integer in 0..2\\*\\*64-1, got -1"),
        (1.5, None, "seed must be an integer"),
        (None, {"battle": 1.7}, "options\\['battle'\\] must be an integer in 0..2\\*\\*63-1"),
        (None, {"battle": True}, "options\\['battle'\\] must be an integer"),
        (None, {"battle": 2**63}, "options\\['battle'\\] must be an integer in 0..2\\*\\*63-1"),
        (None, {"batle": 3}, "unknown reset option 'batle': did you mean 'battle'\\?"),
        (None, {"Battles": 3}, "unknown reset option 'Battles'"),
        (None, [("battle", 3)], "options must be a dict or None"),
    ],
)
def test_a_bad_seed_or_option_is_refused_before_anything_changes(seed, options, message):
    for make in (SoldierEnv, SoldierParallelEnv):
        env = make()
        env.reset(seed=4, options={"battle": 9})
        with pytest.raises(ValueError, match=message):
            env.reset(seed=seed, options=options)
        assert env.battle.index == 9 and env._schedule.seed == 4


def test_the_last_battle_index_plays_and_there_is_none_after_it():
    env = SoldierEnv()
    _, info = env.reset(seed=2, options={"battle": 2**63 - 1})
    assert info["battle"] == 2**63 - 1
    while not env.done:
        env.step([0, 0, 1])
    with pytest.raises(ValueError, match="no battle after 2\\*\\*63-1"):
        env.reset()
    assert env.reset(seed=3, options={"other": "ignored"})[1]["battle"] == 0


def test_pettingzoo_refuses_an_unknown_agent():
    env = SoldierParallelEnv()
    env.reset(seed=1)
    with pytest.raises(ValueError, match="no agent 'goood'"):
        env.step({"goood": [0, 0, 1]})
    with pytest.raises(ValueError, match="is not in MultiDiscrete"):
        env.step({"good": [0.5, 0, 1]})
    assert env.battle.t == 0
