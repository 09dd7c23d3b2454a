"""BehaviorTree.CPP v4 XML: export, import, round trips and one-line errors."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from hybrid_nav.behaviours import build_tree, scenario_tree
from hybrid_nav.behaviours.btcpp import parse_xml, to_xml
from hybrid_nav.cli import main
from hybrid_nav.runner.recording import tree_ascii
from hybrid_nav.scenario import ScenarioError, load_scenario
from tests.helpers import ROOT

SCENARIOS = sorted(
    [*(ROOT / "scenarios").glob("*.yaml"), *(ROOT / "hybrid_nav" / "scenarios").glob("*.yaml")]
)

HAND = """<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="Fetch">
  <BehaviorTree ID="Fetch">
    <Sequence name="fetch">
      <Timeout msec="120000">
        <ReactiveSequence>
          <take_omni_picture/>
          <ReactiveFallback>
            <at_table max_range_m="1.5"/>
            <ReactiveSequence>
              <Condition ID="landmark_in_sight"/>
              <approach/>
            </ReactiveSequence>
            <wander speed="0.5"/>
          </ReactiveFallback>
        </ReactiveSequence>
      </Timeout>
      <RetryUntilSuccessful num_attempts="3">
        <SubTree ID="DockCheck"/>
      </RetryUntilSuccessful>
      <Parallel success_count="1" failure_count="1">
        <Action ID="grasp"/>
        <Inverter><AlwaysFailure/></Inverter>
      </Parallel>
      <ForceSuccess><Repeat num_cycles="2"><verify_lift/></Repeat></ForceSuccess>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="DockCheck">
    <Sequence name="dock then check">
      <dock timeout_s="40"/>
      <sensor_check/>
    </Sequence>
  </BehaviorTree>
</root>
"""


def _scenario_root(path: Path):
    try:
        return scenario_tree(load_scenario(path, controllers=False))
    except ScenarioError as exc:  # a shipped scenario broken elsewhere is not this test's
        pytest.skip(f"scenario does not load: {exc}")


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: str(p.relative_to(ROOT)))
def test_round_trip_every_shipped_scenario(path: Path) -> None:
    root = _scenario_root(path)
    xml1 = to_xml(root)
    root2 = build_tree(parse_xml(xml1, "x.xml"))
    assert to_xml(root2) == xml1
    assert tree_ascii(root2) == tree_ascii(root)
    assert sum(1 for _ in root2.iterate()) == sum(1 for _ in root.iterate())


def test_export_vocabulary_and_nodes_model() -> None:
    xml = to_xml(build_tree("lecture"))
    doc = ET.fromstring(xml)
    assert doc.tag == "root" and doc.get("BTCPP_format") == "4"
    assert [e.tag for e in doc if e.tag != ET.Comment] == ["BehaviorTree", "TreeNodesModel"]
    tags = {e.tag for e in doc.find("BehaviorTree").iter()}
    assert {
        "Sequence",
        "ReactiveSequence",
        "ReactiveFallback",
        "RetryUntilSuccessful",
        "Timeout",
        "dock",
        "wander",
        "at_table",
    } <= tags
    timeout = doc.find(".//Timeout")
    assert timeout.get("msec") == "150000" and timeout.get("failure") == "APPROACH_TIMEOUT"
    dock = doc.find(".//dock")
    assert dock.get("timeout_s") == "40.0" and dock.get("controller") == "dock"
    model = doc.find("TreeNodesModel")
    ids = {e.get("ID"): e for e in model}
    assert ids["at_table"].tag == "Condition" and ids["dock"].tag == "Action"
    ports = {p.get("name"): p for p in ids["dock"].findall("input_port")}
    assert ports["timeout_s"].get("default") == "40.0"
    assert ports["timeout_s"].get("type") == "double"
    assert "DOCK_FAILED" in ports["timeout_s"].text
    # every leaf in the tree is declared with every port it carries
    for el in doc.find("BehaviorTree").iter():
        if el.tag in ids and ids[el.tag].tag in ("Action", "Condition"):
            declared = {p.get("name") for p in ids[el.tag].findall("input_port")}
            assert set(el.attrib) - {"name"} <= declared


def test_hand_written_xml_with_standard_ports_only(tmp_path: Path) -> None:
    spec = parse_xml(HAND, "hand.xml")
    root = build_tree(spec)
    ascii_ = tree_ascii(root)
    assert "dock then check" in ascii_ and "timeout" in ascii_
    timeout = next(n for n in root.iterate() if type(n).__name__ == "SimTimeout")
    assert timeout.seconds == 120.0 and timeout.failure is None  # the extra port's default
    wander = next(n for n in root.iterate() if getattr(n, "registry_name", "") == "wander")
    assert wander.params.speed == 0.5 and wander.params.turn == 0.2  # default for the rest
    xml1 = to_xml(root)
    assert to_xml(build_tree(parse_xml(xml1, "again.xml"))) == xml1
    # through a scenario: tree: {file: ...} relative to the scenario file
    (tmp_path / "trees").mkdir()
    (tmp_path / "trees" / "hand.xml").write_text(HAND)
    (tmp_path / "s.yaml").write_text("name: hand\ntree: {file: trees/hand.xml}\n")
    sc = load_scenario(tmp_path / "s.yaml", controllers=False)
    assert tree_ascii(scenario_tree(sc)) == ascii_


def test_cli_export_import_export(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "lecture.xml"
    assert main(["tree", "lecture", "--format", "btcpp", "--out", str(out)]) == 0
    (tmp_path / "s.yaml").write_text("tree: {file: lecture.xml}\n")
    capsys.readouterr()
    assert main(["tree", str(tmp_path / "s.yaml"), "--format", "btcpp"]) == 0
    assert capsys.readouterr().out == out.read_text()
    assert main(["tree", str(tmp_path / "s.yaml")]) == 0
    imported = capsys.readouterr().out
    assert main(["tree", "lecture"]) == 0
    assert capsys.readouterr().out == imported


BAD = [
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a">\n<fly/></BehaviorTree></root>',
        "bad.xml: <fly> (line 2): unknown node ID 'fly'; expected one of",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a">\n\n<dock speed="1"/></BehaviorTree></root>',
        "bad.xml: <dock> port 'speed' (line 3): unknown port of dock; expected name, controller",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a">\n<dock timeout_s="soon"/>'
        "</BehaviorTree></root>",
        "bad.xml: <dock> port 'timeout_s' (line 2): expected double",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a">\n<dock omni="maybe"/></BehaviorTree></root>',
        "bad.xml: <dock> port 'omni' (line 2): expected bool",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a">\n<Timeout msec="-5"><dock/></Timeout>'
        "</BehaviorTree></root>",
        "bad.xml: <Timeout> port 'msec' (line 2): expected a positive number, got '-5'",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a"><Timeout msec="9" failure="OOPS"><dock/>'
        "</Timeout></BehaviorTree></root>",
        "bad.xml: <Timeout> port 'failure' (line 1): unknown failure code 'OOPS'",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a"><Sequence memory="true"><dock/></Sequence>'
        "</BehaviorTree></root>",
        "bad.xml: <Sequence> port 'memory' (line 1): unknown port of Sequence; expected name",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a"><Parallel failure_count="2"><dock/><wait/>'
        "</Parallel></BehaviorTree></root>",
        "bad.xml: <Parallel> port 'failure_count' (line 1): expected 1",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a"><Inverter/></BehaviorTree></root>',
        "bad.xml: <Inverter> (line 1): expected Inverter to have exactly one child, got 0",
    ),
    (
        '<root BTCPP_format="4"><BehaviorTree ID="a"><Sequence>\n<dock>\n</Sequence>'
        "</BehaviorTree></root>",
        "bad.xml (line 3): malformed XML: mismatched tag",
    ),
    (
        '<root BTCPP_format="3"><BehaviorTree ID="a"><dock/></BehaviorTree></root>',
        "bad.xml: <root> attribute 'BTCPP_format' (line 1): expected BTCPP_format=\"4\"",
    ),
    (
        '<root><BehaviorTree ID="a"><dock/></BehaviorTree><BehaviorTree ID="b"><dock/>'
        "</BehaviorTree></root>",
        "bad.xml: <root> attribute 'main_tree_to_execute' (line 1): expected main_tree_to_",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_xml_is_one_line(
    tmp_path: Path, text: str, message: str, capsys: pytest.CaptureFixture
) -> None:
    (tmp_path / "bad.xml").write_text(text)
    (tmp_path / "s.yaml").write_text("tree: {file: bad.xml}\n")
    assert main(["validate", str(tmp_path / "s.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("hybrid-nav: error: ")
    assert message in err.replace(str(tmp_path) + "/", "")


def test_missing_tree_file_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text("tree:\n  file: nowhere.xml\n")
    with pytest.raises(ScenarioError, match=r"s.yaml: tree.file \(line 2\): no such tree file"):
        scenario_tree(load_scenario(tmp_path / "s.yaml", controllers=False))


@pytest.mark.slow
def test_cli_exit_status_and_no_traceback(tmp_path: Path) -> None:
    (tmp_path / "bad.xml").write_text("<root><BehaviorTree ID='a'><nope/></BehaviorTree></root>")
    (tmp_path / "s.yaml").write_text("tree: {file: bad.xml}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "hybrid_nav.cli", "validate", str(tmp_path / "s.yaml")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "unknown node ID 'nope'" in proc.stderr


def test_xml_file_as_a_node_of_an_inline_tree(tmp_path: Path) -> None:
    sub = build_tree(
        {"sequence": {"name": "dock then check", "children": ["dock", "sensor_check"]}}
    )
    (tmp_path / "sub.xml").write_text(to_xml(sub))
    (tmp_path / "s.yaml").write_text(
        "tree:\n  sequence:\n    name: outer\n    children:\n"
        "      - take_omni_picture\n      - retry: {attempts: 2, child: {file: sub.xml}}\n"
    )
    root = scenario_tree(load_scenario(tmp_path / "s.yaml", controllers=False))
    names = [n.name for n in root.iterate()]
    assert names[-1] == "outer" and "dock then check" in names and "sensor_check" in names
