"""``experiments/shot_first.py``: its openings agree with ``review.engagements``."""

from soldier_deap.arena import get_arena
from soldier_deap.programs.files import load_behaviour
from soldier_deap.review.engagements import engagements
from tests.scripts import load_experiment

shot_first = load_experiment("shot_first")


def test_openings_agree_with_the_engagements():
    arena = get_arena("paper")
    for name in ("champion_walker", "typed_sneaker", "idle"):
        behaviour = load_behaviour(name)
        counts = shot_first.why_shot_first(behaviour, arena, seed=0, battles=60)
        summary = engagements(behaviour, arena, seed=0, battles=60)
        assert sum(counts.values()) == 60
        ours = counts["the soldier shot first, or both at once"]
        assert ours == summary["good first"]["battles"] + summary["both at once"]["battles"]
        enemy = sum(v for k, v in counts.items() if k.startswith("enemy first"))
        assert enemy == summary["bad first"]["battles"], name
        assert counts["no opening"] == summary["no shot"]["battles"], name


def test_an_idle_soldier_is_never_shot_first():
    # placed out of the enemy's sight, it never moves: no battle opens
    counts = shot_first.why_shot_first(load_behaviour("idle"), get_arena("paper"), battles=30)
    assert counts == {"no opening": 30}


def test_a_missing_behaviour_is_an_error_naming_it(capsys):
    assert shot_first.main(["nothere.txt"]) == 2
    assert "nothere.txt" in capsys.readouterr().err
