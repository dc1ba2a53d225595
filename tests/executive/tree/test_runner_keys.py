"""The runner's keys name the classes their values are as text, imported only when a key's type is asked for."""

from executive.schema.ports import type_key
from executive.tree.runner_keys import KEYS


def test_a_key_named_as_text_is_its_type_once_asked_for():
    from executive.mavlink.snapshot import Snapshot
    from executive.tree.blackboard import MissionContext
    from executive.tree.requests import ChangeRequest
    assert KEYS["telemetry"].type is Snapshot
    assert KEYS["mission"].type is MissionContext
    assert KEYS["requests"].type == tuple[ChangeRequest, ...]
    for key in KEYS.values():
        assert key.type_key == type_key(key.type), key.name
