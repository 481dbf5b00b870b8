"""A LayeredGraph file that is wrong is refused with our error naming the file and the field, never
stored as something else (sign 1.5 was stored as +1, sign 300 raised numpy's OverflowError,
fractional node indices were truncated, repeated node names accepted)."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from topokit import LayeredGraph
from topokit.errors import GraphFormatError
from topokit.examples import tiny_layered

GOOD = json.loads(tiny_layered().to_json())


def _edited(**fields) -> dict:
    return {**GOOD, **fields}


CASES = {
    "sign 1.5": (_edited(signs=[1.5, *GOOD["signs"][1:]]), "signs must be whole numbers, got 1.5"),
    "sign 300": (_edited(signs=[300, *GOOD["signs"][1:]]), "signs must be +1"),
    "fractional source": (_edited(sources=[0.5, *GOOD["sources"][1:]]), "sources (node indices) must be whole numbers"),
    "fractional target": (_edited(targets=[1.25, *GOOD["targets"][1:]]), "targets (node indices) must be whole numbers"),
    "text index": (_edited(targets=["b", *GOOD["targets"][1:]]), "targets (node indices) must be whole numbers"),
    "repeated names": (_edited(nodes=[GOOD["nodes"][0]] * len(GOOD["nodes"])), "node names must be distinct"),
    "text weight": (_edited(weights=["heavy", *GOOD["weights"][1:]]), "weights must be numbers"),
}


@pytest.mark.parametrize("name", CASES)
def test_a_wrong_field_is_refused_naming_the_file_and_the_field(name, tmp_path):
    document, message = CASES[name]
    path = tmp_path / "net.json"
    path.write_text(json.dumps(document))
    with pytest.raises(GraphFormatError) as info:
        LayeredGraph.load(path)
    assert str(path) in str(info.value) and message in str(info.value)


@settings(max_examples=40, deadline=None)
@given(value=st.floats(-1e6, 1e6).filter(lambda x: x != int(x)))
def test_no_fraction_is_ever_truncated_into_an_index(value, tmp_path_factory):
    path = tmp_path_factory.mktemp("f") / "net.json"
    path.write_text(json.dumps(_edited(sources=[value, *GOOD["sources"][1:]])))
    with pytest.raises(GraphFormatError, match="whole numbers"):
        LayeredGraph.load(path)


def test_a_folder_is_not_called_a_missing_file(tmp_path):
    with pytest.raises(GraphFormatError, match="is a folder; give a LayeredGraph"):
        LayeredGraph.load(tmp_path)


def test_the_good_file_still_loads(tmp_path):
    path = tmp_path / "net.json"
    path.write_text(json.dumps(GOOD))
    assert LayeredGraph.load(path).to_json() == tiny_layered().to_json()
