"""The leaf registry: leaves by name, with their ports and the roles the executive finds them by."""

import pytest

from behaviours import leaf_registry
from behaviours.base import Leaf
from executive.tree.registry import LeafRegistry, LeafRole


def test_the_executive_finds_leaves_by_role_not_by_name():
    registry = leaf_registry()
    assert registry.for_role(LeafRole.STOP_RTL) == "ReturnToLaunch"
    assert registry.for_role(LeafRole.STOP_LAND) == "LandNow"
    assert registry.for_role(LeafRole.BUILD_MISSION) == "BuildMission"
    assert registry.for_role(LeafRole.PLAN_ROUTE) == "PlanRoute"
    assert registry.roles("PlanRoute") == (LeafRole.PLAN_ROUTE,) and registry.roles("Arm") == ()


def test_a_users_leaf_can_take_a_role_and_two_may_not_share_one():
    class MyPlanner(Leaf):
        roles = (LeafRole.PLAN_ROUTE,)

    class Another(Leaf):
        roles = (LeafRole.PLAN_ROUTE,)

    registry = LeafRegistry()
    registry.register(MyPlanner)
    assert registry.for_role(LeafRole.PLAN_ROUTE) == "MyPlanner"
    with pytest.raises(ValueError, match=r"'MyPlanner' \(from bt-exec\) and 'Another' \(from bt-exec\) "
                                         r"both declare the role plan_route"):
        registry.register(Another)
    assert registry.for_role(LeafRole.PLAN_ROUTE) == "MyPlanner" and "Another" not in registry


def test_a_role_must_be_a_leaf_role():
    class Odd(Leaf):
        roles = ("plan_route",)

    with pytest.raises(TypeError, match="LeafRole"):
        LeafRegistry().register(Odd)


def test_a_key_port_must_say_what_its_key_holds():
    from executive.schema.ports import KeyPort, type_name

    class Untyped(Leaf):
        ports = (KeyPort("plan", str, "mission_plan", access="read"),)

    with pytest.raises(TypeError, match="key port plan says no type"):
        LeafRegistry().register(Untyped)
    # Every shipped leaf says it, and says it readably.
    registry = leaf_registry()
    kinds = {type_name(p.of) for name in registry for p in registry.ports(name) if isinstance(p, KeyPort)}
    assert {"MissionPlan", "list[Poi]", "MissionDocument | None", "bool", "tuple[int, int]"} <= kinds
