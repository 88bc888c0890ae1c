import dataclasses
import json

import numpy as np
import pytest

from soldier_deap.rules import DEFAULT_RULES, Rules

RULES_MD_DEFAULTS = {
    "steps": 100,
    "registers": 8,
    "stack_size": 16,
    "hit_base": 0.9,
    "hit_slope": 0.04,
    "hit_floor": 0.1,
    "injured_factor": 0.6,
    "moving_factor": 0.6,
    "max_nodes": 2000,
    "max_height": 17,
}


def test_defaults_are_the_rules_md_numbers():
    assert DEFAULT_RULES.to_dict() == RULES_MD_DEFAULTS
    assert Rules() == DEFAULT_RULES
    assert [f.name for f in dataclasses.fields(Rules)] == list(RULES_MD_DEFAULTS)


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        DEFAULT_RULES.steps = 5


BAD_VALUES = [
    ("steps", 0),
    ("steps", 10001),
    ("steps", -3),
    ("steps", 10.0),
    ("steps", True),
    ("steps", "100"),
    ("registers", 3),
    ("registers", 65),
    ("registers", 8.0),
    ("stack_size", 0),
    ("stack_size", 1025),
    ("stack_size", False),
    ("max_nodes", 5),
    ("max_nodes", 2000.5),
    ("max_height", 0),
    ("max_height", None),
    ("hit_base", 1.5),
    ("hit_base", -0.1),
    ("hit_base", float("nan")),
    ("hit_base", True),
    ("hit_base", "0.9"),
    ("hit_floor", 1.01),
    ("hit_floor", -1e-9),
    ("injured_factor", 2.0),
    ("moving_factor", -0.5),
    ("hit_slope", -0.01),
    ("hit_slope", float("inf")),
]


@pytest.mark.parametrize("field, value", BAD_VALUES)
def test_validation_error_names_field_and_value(field, value):
    with pytest.raises(ValueError) as info:
        Rules(**{field: value})
    message = str(info.value)
    assert field in message
    assert repr(value) in message or str(value) in message


@pytest.mark.parametrize(
    "changes",
    [
        {"steps": 1},
        {"steps": 10000},
        {"registers": 4},
        {"registers": 64},
        {"stack_size": 1},
        {"stack_size": 1024},
        {"max_nodes": 6},
        {"max_height": 1},
        {"hit_base": 0, "hit_floor": 1, "injured_factor": 0.0, "moving_factor": 1.0},
        {"hit_slope": 0},
        {"hit_slope": 3.5},
    ],
)
def test_boundaries_accepted(changes):
    rules = Rules(**changes)
    for name, value in changes.items():
        assert getattr(rules, name) == value


def test_numbers_are_normalised():
    rules = Rules(steps=np.int64(50), hit_base=1, hit_slope=np.float32(0.5))
    assert type(rules.steps) is int and rules.steps == 50
    assert type(rules.hit_base) is float and rules.hit_base == 1.0
    assert type(rules.hit_slope) is float and rules.hit_slope == 0.5


def test_hit_probability_distance_zero():
    assert DEFAULT_RULES.hit_probability(0.0, False, False) == 0.9


def test_hit_probability_floor():
    assert DEFAULT_RULES.hit_probability(20.0, False, False) == 0.1
    assert DEFAULT_RULES.hit_probability(26.87, False, False) == 0.1
    # 0.9 - 0.04 * 20 = 0.1 (less a rounding error): the floor holds
    assert DEFAULT_RULES.hit_probability(20.0, True, True) == 0.1 * 0.6 * 0.6


def test_hit_probability_linear_part():
    assert DEFAULT_RULES.hit_probability(5.0, False, False) == 0.9 - 0.04 * 5.0
    d = 2.0**0.5
    assert DEFAULT_RULES.hit_probability(d, False, False) == 0.9 - 0.04 * d


def test_hit_probability_factors_multiply_in_order():
    d = 3.0
    base = 0.9 - 0.04 * d
    r = DEFAULT_RULES
    assert r.hit_probability(d, True, False) == base * 0.6
    assert r.hit_probability(d, False, True) == base * 0.6
    assert r.hit_probability(d, True, True) == (base * 0.6) * 0.6
    other = Rules(injured_factor=0.5, moving_factor=0.25)
    assert other.hit_probability(d, True, False) == base * 0.5
    assert other.hit_probability(d, False, True) == base * 0.25
    assert other.hit_probability(d, True, True) == (base * 0.5) * 0.25


def test_hit_probability_custom_rules():
    r = Rules(hit_base=0.5, hit_slope=0.0, hit_floor=0.7)
    assert r.hit_probability(0.0, False, False) == 0.7
    assert r.hit_probability(100.0, False, False) == 0.7


def test_round_trip_dict_and_json():
    rules = Rules(steps=42, hit_base=0.75, max_height=9)
    assert Rules.from_dict(rules.to_dict()) == rules
    assert Rules.from_dict(json.loads(json.dumps(rules.to_dict()))) == rules
    assert Rules.from_dict({}) == DEFAULT_RULES
    assert Rules.from_dict({"steps": 7}) == Rules(steps=7)


def test_from_dict_unknown_keys_are_named():
    with pytest.raises(ValueError) as info:
        Rules.from_dict({"steps": 10, "stepz": 3, "colour": "red"})
    assert "stepz" in str(info.value) and "colour" in str(info.value)


def test_from_dict_validates():
    with pytest.raises(ValueError, match="registers"):
        Rules.from_dict({"registers": 2})


def test_replace():
    rules = DEFAULT_RULES.replace(steps=30, moving_factor=1.0)
    assert rules.steps == 30 and rules.moving_factor == 1.0
    assert rules.registers == 8
    assert DEFAULT_RULES.steps == 100
    with pytest.raises(ValueError, match="steps"):
        DEFAULT_RULES.replace(steps=0)
    with pytest.raises(ValueError, match="nonsense"):
        DEFAULT_RULES.replace(nonsense=1)


def test_hashable():
    assert {Rules(): 1}[Rules()] == 1
