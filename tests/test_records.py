import json

import numpy as np
import pytest

from soldier_deap.records import OUTCOME_DTYPES, BattleRecord, Outcomes

RECORDS = [
    BattleRecord(0, False, 0, 0, False, False, 100, 1),
    BattleRecord(1, True, 2, 0, True, False, 30, 11, trajectory=[(3, 4), (3, 5)]),
    BattleRecord(2, True, 1, 2, False, True, 12, 3),
    BattleRecord(3, True, 2, 2, True, True, 50, 2),
    BattleRecord(4, True, 2, 1, True, False, 60, 5),
]


def test_record_properties():
    draw, perfect, loss, both, hurt_win = RECORDS
    assert draw.draw and not draw.perfect
    assert perfect.perfect and not perfect.draw
    assert not loss.draw and not loss.perfect
    assert not both.draw and not both.perfect
    assert not hurt_win.perfect and not hurt_win.draw
    assert json.loads(json.dumps(perfect.to_dict()))["cells"] == 11
    assert "trajectory" not in perfect.to_dict()


def test_from_records_dtypes_and_shape():
    out = Outcomes.from_records(RECORDS)
    assert len(out) == 5
    for name, dtype in OUTCOME_DTYPES.items():
        array = getattr(out, name)
        assert array.dtype == dtype, name
        assert array.shape == (5,), name
    assert out.steps.tolist() == [100, 30, 12, 50, 60]
    assert out.battle.tolist() == [0, 1, 2, 3, 4]
    assert out.draw.tolist() == [True, False, False, False, False]
    assert out.perfect.tolist() == [False, True, False, False, False]


def test_round_trip_drops_trajectory():
    back = Outcomes.from_records(RECORDS).to_records()
    assert back[1].trajectory is None
    expected = [BattleRecord(**{**r.to_dict()}) for r in RECORDS]
    assert back == expected
    assert all(type(v) in (int, bool) for r in back for v in r.to_dict().values())


def test_battle_defaults_to_position():
    out = Outcomes(
        found=[True, False],
        hits_given=[1, 0],
        hits_taken=[0, 0],
        win=[False, False],
        loss=[False, False],
        steps=[100, 100],
        cells=[4, 1],
    )
    assert out.battle.dtype == np.int64 and out.battle.tolist() == [0, 1]
    assert [r.battle for r in out.to_records()] == [0, 1]


def test_battle_indices_kept():
    records = [
        BattleRecord(**{**r.to_dict(), "battle": 1000 + 7 * i}) for i, r in enumerate(RECORDS)
    ]
    out = Outcomes.from_records(records)
    assert [r.battle for r in out.to_records()] == [1000, 1007, 1014, 1021, 1028]
    assert [r.battle for r in out[2:4].to_records()] == [1014, 1021]


def test_getitem():
    out = Outcomes.from_records(RECORDS)
    part = out[1:3]
    assert isinstance(part, Outcomes) and len(part) == 2
    assert part.to_records() == Outcomes.from_records(RECORDS[1:3]).to_records()
    picked = out[np.array([4, 0])]
    assert picked.battle.tolist() == [4, 0]
    masked = out[out.win]
    assert masked.battle.tolist() == [1, 3, 4]
    single = out[3]
    assert isinstance(single, BattleRecord) and single == BattleRecord(
        3, True, 2, 2, True, True, 50, 2
    )
    assert out[np.int64(-1)].battle == 4
    with pytest.raises(IndexError):
        out[5]
    assert [r.battle for r in out] == [0, 1, 2, 3, 4]


def test_concatenate_and_empty():
    out = Outcomes.from_records(RECORDS)
    joined = Outcomes.concatenate([out[:2], Outcomes.empty(), out[2:]])
    assert joined.equal_battles(out) == []
    assert len(Outcomes.concatenate([])) == 0
    assert len(Outcomes.from_records([])) == 0
    empty = Outcomes.empty()
    assert all(getattr(empty, n).dtype == d for n, d in OUTCOME_DTYPES.items())
    assert empty.to_records() == []


def test_equal_battles():
    a = Outcomes.from_records(RECORDS)
    b = Outcomes.from_records(RECORDS)
    assert a.equal_battles(b) == []
    b.cells[1] += 1
    b.loss[4] = True
    assert a.equal_battles(b) == [1, 4]
    assert b.equal_battles(a) == [1, 4]
    c = Outcomes.from_records(RECORDS)
    c.battle[0] = 99
    assert a.equal_battles(c) == [0]
    with pytest.raises(ValueError, match="5 and 2"):
        a.equal_battles(a[:2])


def test_validation():
    good = Outcomes.from_records(RECORDS).to_dict()
    with pytest.raises(ValueError, match="cells"):
        Outcomes(**{**good, "cells": good["cells"][:3]})
    with pytest.raises(ValueError, match="steps"):
        Outcomes(**{**good, "steps": [[1, 2, 3, 4, 5]]})
    with pytest.raises(ValueError, match="hits_given"):
        Outcomes(**{**good, "hits_given": [0, 0, 300, 0, 0]})
    out = Outcomes(**good)
    assert out.equal_battles(Outcomes.from_records(RECORDS)) == []
