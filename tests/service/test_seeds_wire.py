"""The seeds of a simulation sweep and of a thresholds request are one wire type. (Whether an eta sweep's
``predicted.trajectory`` is computed, ``predict_trajectory``, is tested with the engine's prediction in
tests/engine/test_verification.py.)"""
import pydantic
import pytest
from syncpin import wire

from engine.examples import SIX_NODE_PATTERNS, six_node_network

NET = six_node_network()
EDGES = [[int(a), int(b), float(w)] for a, b, w in zip(NET.sources, NET.targets, NET.weights)]


def request(**extra) -> wire.SimulationRequest:
    return wire.SimulationRequest.model_validate({
        "network": {"num_nodes": 6, "edges": EDGES}, "pattern": {"kind": "clusters", "clusters": SIX_NODE_PATTERNS["S1"]},
        "model": {"name": "lorenz"}, "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1.0,
        "control": {"eta": 0.0}, "sweep": {"parameter": "eta", "values": [0.0, 12.0]}, "t_transient": 20.0,
        "t_measure": 60.0, **extra})


@pytest.mark.parametrize("kind", ["simulation", "thresholds"])
def test_repeated_seeds_are_refused_on_the_seeds_field(kind):
    # one Seeds type serves simulation sweeps and thresholds requests: the 422 names `seeds`
    if kind == "simulation":
        body = request().model_dump() | {"seeds": [1, 2, 1]}
        model = wire.SimulationRequest
    else:
        body = {"network": {"num_nodes": 6, "edges": EDGES}, "model": {"name": "lorenz"},
                "coupling": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "epsilon": 1.0, "seeds": [1, 2, 1]}
        model = wire.ThresholdsRequest
    with pytest.raises(pydantic.ValidationError) as e:
        model.model_validate(body)
    (err,) = e.value.errors()
    assert err["loc"] == ("seeds",) and "must not repeat a seed" in err["msg"]
