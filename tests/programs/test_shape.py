"""A tree's shape (programs.shape): depths and height as DEAP reads them, and the numba copy."""

import random

import numpy as np
import pytest
from deap import gp

from soldier_deap.arena import get_arena
from soldier_deap.evolution import operators
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs import sets, shape
from soldier_deap.rules import Rules


def _deap_depths(tree):
    # DEAP's own reading: a node's depth is the number of subtrees that hold it, less one
    out = []
    for i in range(len(tree)):
        out.append(sum(1 for j in range(i) if tree.searchSubtree(j).stop > i))
    return out


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_depths_and_height_agree_with_deap_and_the_numba_version(set_name):
    config = GPConfig(set_name=set_name, init_min=1, init_max=6)
    toolbox = make_toolbox(config, get_arena("paper"), Rules(max_nodes=400, max_height=12))
    random.seed(5)
    for tree in toolbox.population(n=25):
        expected = _deap_depths(tree)
        assert shape.depths(tree) == expected
        assert shape.height(tree) == tree.height == max(expected)
        assert np.array_equal(operators._depths(tree), np.array(expected))


def test_a_single_leaf_is_at_depth_zero():
    pset = sets.get_pset("plain")
    leaf = gp.PrimitiveTree([pset.mapping["SHOOT"]])
    assert shape.depths(leaf) == [0] and shape.height(leaf) == 0
