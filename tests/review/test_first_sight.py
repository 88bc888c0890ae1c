"""``experiments/first_sight.py``: its classes cover every battle and agree with the engine."""

from soldier_deap import rng
from soldier_deap.arena import get_arena
from soldier_deap.engine import play as fast
from soldier_deap.programs.files import load_behaviour
from tests.scripts import load_experiment

first_sight = load_experiment("first_sight")


def test_the_classes_count_every_battle_and_its_wins():
    arena = get_arena("paper")
    for name in ("champion_sneaker", "typed_sneaker", "scout"):
        behaviour = load_behaviour(name)
        found = first_sight.first_sights(behaviour, arena, seed=3, battles=60)
        assert set(found) <= set(first_sight.CLASSES)
        assert sum(count for count, _, _ in found.values()) == 60, name
        # the same battles in the fast engine: as many won
        outcomes = fast.play(
            behaviour.tree, arena, seed=3, battles=60, first_battle=rng.TEST_FIRST_BATTLE
        )
        assert sum(won for _, won, _ in found.values()) == int(outcomes.win.sum()), name
        for kind, (count, won, distances) in found.items():
            assert 0 <= won <= count
            # a distance for every battle the enemy saw the soldier in, none otherwise
            assert len(distances) == (0 if kind == "never seen by the enemy" else count)


def test_an_idle_soldier_is_never_seen():
    # placed out of the enemy's sight, it never moves
    found = first_sight.first_sights(load_behaviour("idle"), get_arena("paper"), battles=20)
    assert found == {"never seen by the enemy": (20, 0, [])}
    lines = first_sight.table(found, 20)
    assert lines[-1] == "| never seen by the enemy | 100.0% | 0.0% | - |"


def test_a_missing_behaviour_is_an_error_naming_it(capsys):
    assert first_sight.main(["nothere.txt"]) == 2
    assert "nothere.txt" in capsys.readouterr().err
