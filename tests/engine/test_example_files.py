"""The shipped example files (examples/*.edges, used by the README and the CLI examples) are the networks
that engine.examples builds: the files are a copy for users without Python at hand, and must not drift."""
from pathlib import Path

import numpy as np
import pytest

from engine.examples import nepal_network, six_node_network
from engine.network import read_edge_list

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("name, build", [("six_node", six_node_network), ("nepal", nepal_network)])
def test_example_file_is_the_engine_network(name, build):
    shipped, built = read_edge_list(EXAMPLES / f"{name}.edges"), build()
    assert shipped.num_nodes == built.num_nodes
    np.testing.assert_array_equal(shipped.sources, built.sources)
    np.testing.assert_array_equal(shipped.targets, built.targets)
    np.testing.assert_array_equal(shipped.weights, built.weights)
