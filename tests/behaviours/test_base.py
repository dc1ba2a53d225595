"""Leaf's reads of its registered keys give what py_trees' blackboard client gives."""

import py_trees
import pytest

from behaviours.base import Leaf
from behaviours.geofence import GeofenceBreach
from executive.tree.testing import Board


class _OwnKey(Leaf):
    """A user's leaf that registers a key of its own in __init__, not through a port."""

    def __init__(self) -> None:
        super().__init__("own")
        self.bb.register_key(key="camera", access=py_trees.common.Access.READ)

    def update(self) -> py_trees.common.Status:
        return py_trees.common.Status.SUCCESS


def test_a_registered_key_reads_as_the_client_reads_it_under_the_trees_remapping():
    board = Board()
    leaf = GeofenceBreach(mission="survey_context")  # the tree remapped the port to another key
    assert leaf.optional("mission") is None
    with pytest.raises(KeyError):
        leaf.registered("mission")
    board.put("mission", "not this one")
    assert leaf.optional("mission") is None
    board.put("survey_context", "this one")
    assert leaf.registered("mission") == leaf.bb.mission == "this one"
    assert leaf.telemetry is board.get("telemetry") is leaf.bb.telemetry
    assert leaf.fired is False
    board.put("emergency", ("geofence",))
    assert leaf.fired is True


def test_a_key_the_leaf_registered_itself_is_read_through_the_client():
    board = Board()
    leaf = _OwnKey()
    assert leaf.optional("camera") is None
    board.put("camera", "ready")
    assert leaf.registered("camera") == "ready"
    with pytest.raises(AttributeError):  # the client's access check: never registered
        leaf.registered("lens")


def test_with_the_activity_stream_on_the_reads_are_recorded():
    board = Board()
    leaf = GeofenceBreach()
    py_trees.blackboard.Blackboard.enable_activity_stream()
    try:
        assert leaf.telemetry is board.get("telemetry")
        assert leaf.fired is False
        stream = py_trees.blackboard.Blackboard.activity_stream
        assert stream is not None
        seen = {(item.client_name, item.key, item.activity_type) for item in stream.data}
        assert (leaf.name, "/telemetry", "READ") in seen
        assert (leaf.name, "/emergency", "ACCESSED") in seen  # a key it may write: py_trees' word for a read
    finally:
        py_trees.blackboard.Blackboard.disable_activity_stream()
