"""BehaviorTree.CPP v4 export: the XML loads and ticks in BehaviorTree.CPP itself (behaviortreepy).

behaviortreepy 0.1.4 registers Python nodes without ports (``register_simple_action`` takes a
name and a callback), and BT.CPP refuses an XML port its node type does not declare.  So the
exported document is checked twice: BT.CPP parses and verifies it as written (every node
registered under its TreeNodesModel ID), and it is ticked with each custom node turned into a
``SubTree`` of that ID whose body is a Python stub: the port remappings then go through BT.CPP's
own blackboard remapping, so a stub reads each input port (a missing entry fails the tick:
a value no earlier node wrote) and writes each output port, as the model declares them.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from adl_exec.cli import main
from adl_exec.export_btcpp import export_btcpp4
from adl_exec.registry import SkillRegistry
from adl_exec.schema import load_task

bt = pytest.importorskip("behaviortreepy")

ROOT = Path(__file__).resolve().parents[1]
BUILTIN = {"Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "Parallel",
           "RetryUntilSuccessful", "Repeat", "Timeout", "Sleep", "IfThenElse", "ForceSuccess",
           "ForceFailure", "Inverter", "SubTree"}


def _xml(tree: str) -> str:
    registry = SkillRegistry()
    return export_btcpp4(load_task(ROOT / tree, registry), registry)


def _models(root: ET.Element) -> dict[str, ET.Element]:
    return {m.get("ID"): m for m in root.find("TreeNodesModel")}


@pytest.mark.parametrize("tree", ["trees/open_door.yaml", "trees/self_feeding.yaml"])
def test_document_declares_every_custom_node_and_port(tree: str) -> None:
    root = ET.fromstring(_xml(tree))
    assert root.get("BTCPP_format") == "4"
    models = _models(root)
    trees = {b.get("ID") for b in root.findall("BehaviorTree")}
    assert root.get("main_tree_to_execute") in trees
    for el in root.iter():
        if el.tag in BUILTIN or el.tag in ("root", "BehaviorTree", "TreeNodesModel") or \
                el in list(root.find("TreeNodesModel").iter()):
            if el.tag == "SubTree" and el.get("ID") is not None:
                assert el.get("ID") in trees, el.get("ID")
            continue
        assert el.tag in models, f"custom node {el.tag} missing from TreeNodesModel"
        declared = {p.get("name"): p for p in models[el.tag]}
        for attr in el.attrib:
            if attr != "name":
                assert attr in declared, f"{el.tag}.{attr} is not a declared port"
                assert declared[attr].get("type"), f"{el.tag}.{attr} has no type"
    assert "safe_retreat" in trees if "door" in tree else True


def test_door_ports_are_typed_from_the_skills() -> None:
    models = _models(ET.fromstring(_xml("trees/open_door.yaml")))
    ports = {p.get("name"): (p.tag, p.get("type")) for p in models["detect_handle"]}
    assert ports == {"handle": ("output_port", "HandleEstimate"),
                     "door": ("output_port", "DoorEstimate")}
    grasp = {p.get("name"): (p.tag, p.get("type")) for p in models["grasp"]}
    assert grasp["traj"] == ("output_port", "Trajectory")
    assert grasp["obj"][0] == "input_port"
    assert models["ArmAt"].tag == "Condition"


def _stub_factory(models: dict[str, ET.Element], trace: list[str], fail: set[str],
                  suffix: str = ""):
    """A factory with a Python node ``ID + suffix`` for every TreeNodesModel ID."""
    factory = bt.BehaviorTreeFactory()
    for ident, model in models.items():
        ins = [p.get("name") for p in model if p.tag in ("input_port", "inout_port")]
        outs = [p.get("name") for p in model if p.tag in ("output_port", "inout_port")]

        def tick(node, ident=ident, ins=ins, outs=outs):
            board = node.config().blackboard
            for k in ins:
                board.get_string(k)          # an entry no earlier node wrote raises: FAILURE
            trace.append(ident)
            for k in outs:
                board.set_string(k, f"{ident}.{k}")
            return bt.NodeStatus.FAILURE if ident in fail else bt.NodeStatus.SUCCESS

        register = factory.register_simple_condition if model.tag == "Condition" \
            else factory.register_simple_action
        register(ident + suffix, tick)
    return factory


def _as_subtrees(text: str) -> str:
    """Every custom node becomes ``<SubTree ID=its ID ...ports...>`` over its stub (and every
    ``Sleep`` 0 ms)."""
    root = ET.fromstring(text)
    models = _models(root)
    for el in list(root.iter()):
        if el.tag == "Sleep":            # BT.CPP sleeps in wall time; the order is what counts
            el.set("msec", "0")
        if el.tag in models:
            el.set("ID", el.tag)
            el.tag = "SubTree"
    for ident in models:
        body = ET.SubElement(root, "BehaviorTree", ID=ident)
        ET.SubElement(body, ident + "__stub")
    root.remove(root.find("TreeNodesModel"))
    return ET.tostring(root, encoding="unicode")


def _tick(tree: str, fail: set[str] = frozenset(), home: bool = True
          ) -> tuple[object, list[str]]:
    text = _xml(tree)
    models = _models(ET.fromstring(text))
    as_written = _stub_factory(models, [], set(fail))
    as_written.register_behavior_tree_from_text(text)     # BT.CPP verifies the XML as written
    assert ET.fromstring(text).get("main_tree_to_execute") in \
        as_written.registered_behavior_trees()
    trace: list[str] = []
    factory = _stub_factory(models, trace, set(fail), "__stub")
    board = bt.Blackboard.create()
    if home:
        board.set_string("home", "world.home")             # the world's named configuration
    tree_obj = factory.create_tree_from_text(_as_subtrees(text), board)
    return tree_obj.tick_while_running(1), trace


def test_door_xml_ticks_in_behaviortree_cpp_in_the_py_trees_order() -> None:
    status, trace = _tick("trees/open_door.yaml")
    assert status == bt.NodeStatus.SUCCESS
    # stubs all succeed: the arm is "home" at once, one attempt, the door path, the cleanup
    assert trace == ["openGripper", "ArmAt", "ResetState", "detect_handle",
                     "updatePlanningScene", "grasp", "turn", "pull", "senseDoor",
                     "returnHandle", "release", "senseDoor", "moveTo",
                     "openGripper", "clearAllowedContacts"]


def test_door_xml_failing_perception_retries_aborts_and_still_cleans_up() -> None:
    # a fixed mount: the base-placement check fails too, so no drive and no second round
    status, trace = _tick("trees/open_door.yaml",
                          fail={"detect_handle", "abort", "isBasePlacementPossible"})
    assert status == bt.NodeStatus.FAILURE
    assert trace.count("detect_handle") == 9            # 3 attempts x 3 perception retries
    assert trace.count("grasp") == 0
    assert trace[-3:] == ["abort", "openGripper", "clearAllowedContacts"]


def test_door_xml_reads_its_inputs_through_the_blackboard() -> None:
    _, trace = _tick("trees/open_door.yaml", home=False)
    # ArmAt(pose={home}) and isMotionPossible(goal={home}) fail: nothing wrote 'home', so
    # every attempt fails in its safe start and the door is never perceived
    assert "ArmAt" not in trace and "isMotionPossible" not in trace
    assert trace.count("openGripper") >= 3 and "detect_handle" not in trace


def test_feeding_xml_ticks_three_bites() -> None:
    status, trace = _tick("trees/self_feeding.yaml")
    assert status == bt.NodeStatus.SUCCESS
    assert trace.count("feedUser") == 3 and trace.count("grabFood") == 3
    assert trace.index("grasp") < trace.index("grabFood") < trace.index("release")


def test_export_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "open_door.xml"
    assert main(["export", str(ROOT / "trees/open_door.yaml"), "--format", "btcpp4",
                 "-o", str(out)]) == 0
    assert ET.parse(out).getroot().get("BTCPP_format") == "4"
    bad = tmp_path / "bad.yaml"
    bad.write_text("task: x\ntree:\n  sequence: 3\n")
    assert main(["export", str(bad), "-o", str(tmp_path / "x.xml")]) == 2
    assert "bad.yaml:" in capsys.readouterr().err
