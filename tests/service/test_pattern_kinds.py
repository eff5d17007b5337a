"""The one registry of pattern kinds: the wire union (``syncpin.wire.PATTERN_MODELS``) and the engine's
function for each kind (``engine.patterns.PATTERN_BUILDERS``), and one 422 location for a bad field of a
pattern whichever layer refuses it: the SDK's wire validation, the service's (the bridge parses the body in
the engine pool) or the engine's own checks, over real HTTP (``live_service``)."""
from __future__ import annotations

import inspect

import httpx
import pytest
import syncpin
from syncpin import _requests, wire
from test_api import nepal_edges

NEPAL = {"num_nodes": 15, "edges": nepal_edges()}


def test_every_wire_kind_has_its_engine_function_taking_its_fields():
    from engine.patterns import PATTERN_BUILDERS

    assert list(PATTERN_BUILDERS) == list(wire.PATTERN_MODELS)
    for kind, model in wire.PATTERN_MODELS.items():
        parameters = inspect.signature(PATTERN_BUILDERS[kind]).parameters
        assert set(model.model_fields) - {"kind"} <= set(parameters), kind


def _factors(index: int) -> dict:
    return {"kind": "factors", "choice": [{"factor": index, "clusters": [[0, 1, 2, 3, 4]]}]}


def test_a_bad_factor_in_a_factors_pattern_has_one_location_from_every_layer(live_service):
    # factor -1 breaks the wire model (ge=0); factor 99 passes it, and the engine refuses it (Nepal has 3).
    paths = {}
    with pytest.raises(syncpin.InvalidInput) as err:  # the SDK's wire validation, before anything is sent
        _requests.analysis_request(NEPAL, _factors(-1), None, None)
    paths["sdk wire validation"] = err.value.field
    with httpx.Client(base_url=live_service, timeout=60) as http:
        for layer, index in (("service wire validation", -1), ("engine", 99)):
            r = http.post("/v1/analyses", json={"network": NEPAL, "pattern": _factors(index)})
            assert r.status_code == 422, r.text
            loc = r.json()["detail"][0]["loc"]
            assert loc[0] == "body"
            paths[layer] = ".".join(map(str, loc[1:]))
    with syncpin.Client(live_service, timeout=60) as api, pytest.raises(syncpin.ValidationError) as err:
        api.analyze(NEPAL, _factors(99))  # the engine's refusal, as the SDK reads the 422
    paths["engine, through the sdk"] = err.value.field
    assert set(paths.values()) == {"pattern.choice.0.factor"}, paths


@pytest.mark.parametrize("pattern, words", [({"kind": "subgroup"}, "generators"),
                                            ({"kind": "sideways"}, "unknown pattern kind")])
def test_the_engine_names_a_kind_it_cannot_build(pattern, words):
    from engine.errors import InvalidInput
    from engine.examples import nepal_network
    from engine.patterns import build_pattern

    with pytest.raises(InvalidInput) as err:
        build_pattern(nepal_network(), pattern)
    assert err.value.field == "pattern" and words in err.value.reason


def test_a_bad_generator_has_one_location_from_the_sdk_and_the_service(live_service):
    # A node id of -1 inside a generator: pydantic tries both members of the generator union (image list,
    # cycles) and names them in its locations; neither layer passes those names on.
    pattern = {"kind": "subgroup", "generators": [[1, -1]]}
    with pytest.raises(syncpin.InvalidInput) as err:
        _requests.analysis_request(NEPAL, pattern, None, None)
    r = httpx.post(live_service + "/v1/analyses", json={"network": NEPAL, "pattern": pattern}, timeout=60)
    assert r.status_code == 422, r.text
    locs = {".".join(map(str, d["loc"][1:])) for d in r.json()["detail"]}
    assert err.value.field in locs and err.value.field.startswith("pattern.generators.0"), (err.value.field, locs)
    assert all("[" not in loc for loc in locs), locs
