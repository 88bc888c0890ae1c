"""The environments follow their APIs and replay the engine's battles exactly.

Gymnasium's ``check_env`` and PettingZoo's ``parallel_api_test`` pass without
warnings; both render modes give the right types; an episode driven by an
evolved program (examples, a contextual individual, random trees of all three
sets) is the reference engine's battle for the same seed and index, step by
step, down to the random stream's state.
"""

import random
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

from soldier_deap import codes
from soldier_deap.engine.reference import Battle, compile_program
from soldier_deap.envs import (
    ENV_ID,
    ProgramPolicy,
    ScriptPolicy,
    SoldierEnv,
    SoldierParallelEnv,
    core,
    parallel_env,
)
from soldier_deap.programs import sets
from soldier_deap.programs.files import load_behaviour, parse_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.records import Outcomes
from soldier_deap.rules import Rules
from soldier_deap.scores import battle_points
from tests.engine.test_agreement import HAND_TREES  # together they use every node of each set

SEED = 11
# The engine's event key that names the program's action node, not what it did.
RUN_KEYS = ("action",)
SHARED_KEYS = ("step", "good_shot", "bad_shot", "good_hit", "bad_hit", "good", "bad", "ihb", "iwg")

# Glances behind each step (turn around twice): it can see the enemy at a facing it
# does not end on, which only the action's look-round flag can say.
GLANCER = (
    "RETURN(IFGTZ(ADD(TURN_AROUND, TURN_AROUND), MOVE_LEFT, "
    "IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, IFGTZ(TURN_RIGHT, SHOOT, MOVE_RIGHT))), "
    "0.0, 0.0, 0.0, 0.0)"
)

STAGES = parse_behaviour(
    "# set: stack\n# context: stages\n"
    + "".join(
        f"gene {stage}: {load_behaviour(name).tree}\n"
        for stage, name in zip(
            ("normal", "favourable", "panic", "retreated", "search"),
            ("turn_and_shoot", "scout", "wall_walker", "scout", "turn_and_shoot"),
            strict=True,
        )
    ),
    "<stages>",
)


def engine_record(policy, arena, battle, rules=None):
    rules = rules or Rules()
    trees, selector = policy.behaviour.for_arena(arena, rules)
    pset = policy.behaviour.pset(rules)
    programs = [compile_program(t, pset) for t in trees]
    game = Battle(programs, arena, rules, SEED, battle, selector)
    return game.play(trajectory=True), game.stream


def same_record(a, b):
    fields = ("found", "hits_given", "hits_taken", "win", "loss", "steps", "cells", "battle")
    return all(getattr(a, f) == getattr(b, f) for f in fields)


def play_gym(env, policy, battle):
    env.reset(seed=SEED, options={"battle": battle})
    events, total = [], 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(policy.act(env))
        events.append(info["event"])
        total += reward
        if terminated or truncated:
            return events, info["record"], total


def check_gym_matches_engine(policy, battles, arena_name="paper"):
    env = SoldierEnv(map=arena_name)
    for battle in battles:
        expected, stream = engine_record(policy, env.arena, battle)
        events, record, total = play_gym(env, policy, battle)
        assert same_record(record, expected), (policy, battle)
        assert len(events) == len(expected.trajectory) - 1
        for got, want in zip(events, expected.trajectory[1:], strict=True):
            keys = (set(got) | set(want)) - set(RUN_KEYS)
            assert {k: got.get(k) for k in keys} == {k: want.get(k) for k in keys}
        assert (env.battle.stream.state, env.battle.stream.draws) == (stream.state, stream.draws)
        points = battle_points(Outcomes.from_records([expected]))[0]
        assert total == pytest.approx(points)


def no_warnings(run):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run()
    assert [str(w.message) for w in caught] == []


# == APIs =======================================================================


def test_gymnasium_check_env_passes_without_warnings():
    env = gymnasium.make(ENV_ID)  # a spec, so check_env also tries every render mode
    no_warnings(lambda: check_env(env.unwrapped))
    env.close()


def test_gymnasium_check_env_under_other_rules_and_map():
    env = SoldierEnv(map="bunker", rules=Rules(steps=12, stack_size=4), reward="outcome")
    no_warnings(lambda: check_env(env, skip_render_check=True))


def test_pettingzoo_parallel_api_test_passes_without_warnings():
    no_warnings(lambda: parallel_api_test(parallel_env(), num_cycles=120))


@pytest.mark.parametrize("make", [SoldierEnv, SoldierParallelEnv])
def test_render_modes(make):
    text_env, image_env = make(render_mode="ansi"), make(render_mode="rgb_array")
    text_env.reset(seed=3)
    image_env.reset(seed=3)
    text, image = text_env.render(), image_env.render()
    assert isinstance(text, str)
    lines = text.splitlines()
    assert all(len(line) == codes.SIZE for line in lines[: codes.SIZE])
    assert sum(line.count("G") + line.count("B") for line in lines[: codes.SIZE]) == 2
    assert isinstance(image, np.ndarray) and image.dtype == np.uint8
    assert image.shape == (codes.SIZE * 16, codes.SIZE * 16, 3)
    assert make().render() is None  # no render mode: nothing


def test_reset_schedule_picks_battles():
    env = SoldierEnv()
    _, info = env.reset(seed=5)
    assert (info["seed"], info["battle"]) == (5, 0)
    assert env.reset()[1]["battle"] == 1
    assert env.reset(options={"battle": 40})[1] == {"seed": 5, "battle": 40}
    assert env.reset()[1]["battle"] == 41
    placed = Battle([], env.arena, env.rules, 5, 41)
    assert env.battle.good.cell == placed.good.cell and env.battle.bad.cell == placed.bad.cell


def test_bad_actions_and_finished_battles_are_refused():
    env = SoldierEnv(rules=Rules(steps=2))
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0, 0, 0])
    env.reset(seed=1)
    with pytest.raises(ValueError, match="not in"):
        env.step([8, 0, 0])
    env.step([0, 0, 0])
    assert env.step([0, 0, 0])[3]  # truncated after rules.steps
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0, 0, 0])


def test_missing_extra_names_the_install_command():
    with pytest.raises(ImportError, match=r"pip install -e '\.\[env\]' in the soldier-deap clone"):
        core.require("soldier_deap_no_such_module")
    script = (
        "import sys\n"
        "sys.modules['gymnasium'] = sys.modules['pettingzoo'] = None  # as if not installed\n"
        "import soldier_deap.envs as envs\n"
        "try:\n    envs.SoldierEnv\nexcept ImportError as e:\n    print(e)\n"
    )
    root = Path(__file__).resolve().parents[2]
    out = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True)
    assert "pip install -e '.[env]' in the soldier-deap clone" in out.stdout, out.stderr


# == What an action does ===========================================================


def test_look_round_finds_an_enemy_behind():
    env = SoldierEnv()
    env.reset(seed=0)
    b, arena = env.battle, env.arena
    b.bad.cell, b.bad.facing = arena.cell(3, 3), 1  # facing N
    b.good.cell, b.good.facing = arena.cell(3, 6), 5  # facing S, the enemy is behind
    obs = env.observe()
    assert obs["flags"][core.FLAGS.index("sees")] == 0 and obs["sight"][4] == 1
    obs = env.step([0, 0, core.NOTHING])[0]
    assert obs["flags"][core.FLAGS.index("has_seen")] == 0
    obs = env.step([0, 1, core.NOTHING])[0]  # looks round, keeps its facing
    assert obs["facing"] == 5 and obs["flags"][core.FLAGS.index("has_seen")] == 1
    assert list(obs["enemy"]) == [3, 3, 1]
    obs = env.step([4, 0, core.MOVE + 0])[0]  # turn around, then a step ahead (north)
    assert obs["facing"] == 1 and list(obs["position"]) == [3, 5]


def test_pettingzoo_bad_soldier_moves_and_hears():
    env = SoldierParallelEnv()
    obs, _ = env.reset(seed=2)
    b = env.battle
    start = b.bad.cell
    legal = [r for r in range(8) if b.arena.step_to[start, codes.turn(b.bad.facing, r) - 1] >= 0]
    env.step({"good": [0, 0, core.SHOOT], "bad": [0, 0, core.MOVE + legal[0]]})
    assert b.bad.cell != start and b.bad.visited == {start, b.bad.cell}
    assert env.observe("bad")["heard"] > 0  # heard the good soldier's shot, wherever it stands


# == Programs drive the environments exactly as the engine plays them ================


@pytest.mark.parametrize("name", ["scout", "turn_and_shoot", "typed_scout", "wall_walker"])
def test_example_episodes_match_the_engine(name):
    check_gym_matches_engine(ProgramPolicy(name), range(6))


def test_contextual_individual_matches_the_engine():
    check_gym_matches_engine(ProgramPolicy(STAGES), range(4))


@pytest.mark.parametrize("set_name", ["plain", "stack", "typed"])
def test_random_and_hand_trees_match_the_engine(set_name):
    rng = random.Random(2024)
    pset = sets.get_pset(set_name)
    trees = [sets.gen_program(pset, 4, 7, rng=rng) for _ in range(6)]
    trees += [parse_program(line, pset) for line in HAND_TREES[set_name]]
    for i, tree in enumerate(trees):
        map_name = ("paper", "bunker", "corridors")[i % 3]
        check_gym_matches_engine(ProgramPolicy(tree, set_name), range(3), map_name)


def test_actions_alone_replay_a_program_without_random_nodes():
    """What a program did in a step is one action: replayed alone, it is the same battle."""
    for line in (GLANCER, str(load_behaviour("scout").tree)):
        policy = ProgramPolicy(parse_program(line, sets.get_pset("stack")), "stack")
        looked = 0
        for battle in range(8):
            env, replay = SoldierEnv(), SoldierEnv()
            env.reset(seed=SEED, options={"battle": battle})
            replay.reset(seed=SEED, options={"battle": battle})
            done = False
            while not done:
                action = policy.act(env)
                looked += int(action[1])
                _, _, terminated, truncated, info = env.step(action)
                _, _, _, _, again = replay.step(action)
                for key in ("step", "good_shot", "bad_shot", "good_hit", "bad_hit", "good", "bad"):
                    assert again["event"][key] == info["event"][key]
                assert again["event"].get("seen") == info["event"].get("seen")
                done = terminated or truncated
            assert same_record(again["record"], info["record"])
        if line == GLANCER:
            assert looked > 0  # the flag was needed, and it did its work


def test_pettingzoo_with_the_script_is_the_engine_battle():
    policy, script = ProgramPolicy("scout"), ScriptPolicy()
    env = SoldierParallelEnv()
    for battle in range(5):
        expected, stream = engine_record(policy, env.arena, battle)
        env.reset(seed=SEED, options={"battle": battle})
        events = []
        while env.agents:
            actions = {"good": policy.act(env, "good"), "bad": script.act(env, "bad")}
            _, _, _, _, infos = env.step(actions)
            events.append(infos["good"]["event"])
        assert same_record(infos["good"]["record"], expected)
        for got, want in zip(events, expected.trajectory[1:], strict=True):
            assert {k: got[k] for k in SHARED_KEYS} == {k: want[k] for k in SHARED_KEYS}
            assert got["moved"]["good"] == want["moved"] and not got["moved"]["bad"]
        assert env.battle.stream.state == stream.state


def test_pettingzoo_programs_can_drive_both_soldiers():
    policy = ProgramPolicy("scout")
    env = SoldierParallelEnv(reward="outcome")
    env.reset(seed=4)
    returns = {"good": 0.0, "bad": 0.0}
    while env.agents:
        actions = {agent: policy.act(env, agent) for agent in env.agents}
        rewards = env.step(actions)[1]
        for agent, reward in rewards.items():
            returns[agent] += reward
    assert set(returns.values()) <= {-1.0, 0.0, 1.0}
    assert len(env.battle.bad.visited) > 1  # the bad soldier walked
