"""BehaviorTree.CPP v4 XML (the format Groot2 edits): export a py_trees tree, import it back.

Export (:func:`to_xml`) walks the built py_trees tree, so a built-in tree (``lecture``), an
inline tree and a tree read from XML all export the same way. Import (:func:`load_xml`,
:func:`parse_xml`) turns the XML into an inline-tree spec (the grammar of
:mod:`hybrid_nav.behaviours.yaml_tree`), checked node by node with the XML's line numbers, which
:func:`~hybrid_nav.behaviours.yaml_tree.build_tree` then builds. Every inline tree and every
built-in tree can be written in that grammar, so export -> import -> export is the identity.

The vocabulary is BT.CPP's own; what BT.CPP lacks travels in extra ports, each with a default
so a tree written by hand (or in Groot2) with only the standard ports loads:

=========================  =====================================  ==============================
py_trees (inline kind)     BT.CPP node                            ports (extra ones *starred*)
=========================  =====================================  ==============================
sequence, memory           ``Sequence``
sequence, no memory        ``ReactiveSequence``
selector, memory           ``Fallback``
selector, no memory        ``ReactiveFallback``
parallel                   ``Parallel``                           success_count (-1: all, 1:
                                                                  one), failure_count (1),
                                                                  *synchronise* (true)
retry                      ``RetryUntilSuccessful``               num_attempts
repeat                     ``Repeat``                             num_cycles
timeout (simulated time)   ``Timeout``                            msec, *failure* (a failure
                                                                  code, default none)
rate (simulated time)      ``Rate`` (not in BT.CPP)               hz
inverter                   ``Inverter``
failure_is_success         ``ForceSuccess``
success_is_failure         ``ForceFailure``
success_is_running         ``KeepRunningUntilFailure``
failure_is_running, ...    ``FailureIsRunning``, ``RunningIsFailure``, ``RunningIsSuccess``
success/failure/running    ``AlwaysSuccess``, ``AlwaysFailure``, ``AlwaysRunning``
library behaviour          its registry name (``dock``, ...)      its parameters
=========================  =====================================  ==============================

py_trees' ``memory`` flag is the BT.CPP reactive/non-reactive distinction (a memory sequence
resumes at its running child as BT.CPP's ``Sequence`` does; a no-memory one re-ticks from the
first child as ``ReactiveSequence``), so it needs no extra port. Port values are text: numbers,
``true``/``false`` and ``null`` as YAML reads them, lists and mappings as JSON.

Every mistake in an XML file raises :class:`~hybrid_nav.scenario.ScenarioError`, one line
naming the file, the element (its line) and the port, and what was expected.
"""

from __future__ import annotations

import json
import re
import typing
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any
from xml.parsers import expat

import py_trees
import yaml
from pydantic import BaseModel, ValidationError

from hybrid_nav.behaviours import registry
from hybrid_nav.behaviours.base import Condition
from hybrid_nav.behaviours.context import FAILURE_CODES
from hybrid_nav.behaviours.decorators import SimRate, SimTimeout
from hybrid_nav.scenario import ScenarioError

FORMAT = "4"

# composites: BT.CPP ID -> (inline kind, memory)
_COMPOSITES = {
    "Sequence": ("sequence", True),
    "ReactiveSequence": ("sequence", False),
    "Fallback": ("selector", True),
    "ReactiveFallback": ("selector", False),
}
# decorators without ports: py_trees class -> BT.CPP ID, and BT.CPP ID -> inline kind
_SIMPLE = {
    py_trees.decorators.Inverter: ("Inverter", "inverter"),
    py_trees.decorators.FailureIsSuccess: ("ForceSuccess", "failure_is_success"),
    py_trees.decorators.SuccessIsFailure: ("ForceFailure", "success_is_failure"),
    py_trees.decorators.SuccessIsRunning: ("KeepRunningUntilFailure", "success_is_running"),
    py_trees.decorators.FailureIsRunning: ("FailureIsRunning", "failure_is_running"),
    py_trees.decorators.RunningIsFailure: ("RunningIsFailure", "running_is_failure"),
    py_trees.decorators.RunningIsSuccess: ("RunningIsSuccess", "running_is_success"),
}
_SIMPLE_IDS = {bt: kind for bt, kind in _SIMPLE.values()}
_LEAVES = {
    py_trees.behaviours.Success: ("AlwaysSuccess", "success"),
    py_trees.behaviours.Failure: ("AlwaysFailure", "failure"),
    py_trees.behaviours.Running: ("AlwaysRunning", "running"),
}
_LEAF_IDS = {bt: kind for bt, kind in _LEAVES.values()}

# the ports of the control nodes: ID -> [(port, type, default or None, description)]
_PORTS: dict[str, list[tuple[str, str, str | None, str]]] = {
    "Parallel": [
        (
            "success_count",
            "int",
            "-1",
            "children that must succeed: -1 all (py_trees SuccessOnAll), 1 one (SuccessOnOne)",
        ),
        ("failure_count", "int", "1", "children whose failure fails the parallel (py_trees: 1)"),
        (
            "synchronise",
            "bool",
            "true",
            "(py_trees) with success_count -1: a succeeded child "
            "is not ticked again until all have",
        ),
    ],
    "RetryUntilSuccessful": [("num_attempts", "int", None, "attempts before FAILURE")],
    "Repeat": [("num_cycles", "int", None, "successes before SUCCESS")],
    "Timeout": [
        ("msec", "unsigned int", None, "FAILURE after this many milliseconds of simulated time"),
        (
            "failure",
            "std::string",
            "",
            "(hybrid_nav) the failure code recorded on a timeout: " + ", ".join(FAILURE_CODES),
        ),
    ],
    "Rate": [
        (
            "hz",
            "double",
            None,
            "(hybrid_nav) tick the child at most this often per simulated second",
        )
    ],
}
_CUSTOM = {
    "Rate": "Decorator",
    "FailureIsRunning": "Decorator",
    "RunningIsFailure": "Decorator",
    "RunningIsSuccess": "Decorator",
    "AlwaysRunning": "Action",
}
"""Node types not in BT.CPP's library (declared in every file's TreeNodesModel)."""
_EXTENDED = {"Parallel": "Control", "Timeout": "Decorator"}
"""BT.CPP nodes carrying an extra port (declared too, so Groot2 shows the extra port)."""
_TOLERATED = {"_description", "_uid", "_fullpath"}
"""BT.CPP attributes accepted on any node and ignored."""


# ------------------------------------------------------------------------------ values
def encode(value: Any) -> str:
    """A parameter value as port text (YAML scalars; lists and mappings as JSON)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return json.dumps(value)
    if isinstance(value, BaseModel):
        value = value.model_dump(mode="json")
    return json.dumps(value, separators=(", ", ": "), default=str)


def _decode(text: str) -> Any:
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def _num(x: float) -> str:
    """A derived float (seconds -> msec, period -> hz) as short text: 12 significant digits."""
    return f"{x:.12g}"


def _type_name(annotation: Any) -> str:
    """A C++-flavoured type name for Groot2's port list."""
    simple = {float: "double", int: "int", bool: "bool", str: "std::string"}
    if annotation in simple:
        return simple[annotation]
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return "std::string"
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if origin is not None and len(args) == 1 and args[0] in simple:
        return simple[args[0]]
    return registry._type_name(annotation)


# ------------------------------------------------------------------------------ export
class ExportError(ScenarioError):
    """A py_trees node with no BT.CPP form (a behaviour that is neither registered nor one of
    the inline grammar's composites, decorators and leaves)."""


def tree_id(root: py_trees.behaviour.Behaviour) -> str:
    """The ``BehaviorTree`` ID: the root's name with every character outside ``[A-Za-z0-9_]``
    replaced by ``_``."""
    return re.sub(r"[^A-Za-z0-9_]", "_", root.name) or "tree"


def preorder(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """The nodes in document order (a node before its children): node ``i`` has ``_uid``
    ``i + 1`` in :func:`to_xml` with ``uids``."""
    out = [root]
    for child in root.children:
        out.extend(preorder(child))
    return out


def _element(node: py_trees.behaviour.Behaviour) -> ET.Element:
    cls = type(node)
    attrs: dict[str, str] = {"name": node.name}
    children = list(node.children)
    if type(node) is py_trees.composites.Sequence or type(node) is py_trees.composites.Selector:
        kind = "sequence" if cls is py_trees.composites.Sequence else "selector"
        tag = next(t for t, (k, m) in _COMPOSITES.items() if k == kind and m == node.memory)
    elif type(node) is py_trees.composites.Parallel:
        tag = "Parallel"
        policy = node.policy
        if type(policy) is py_trees.common.ParallelPolicy.SuccessOnAll:
            attrs.update(
                success_count="-1", failure_count="1", synchronise=encode(bool(policy.synchronise))
            )
        elif type(policy) is py_trees.common.ParallelPolicy.SuccessOnOne:
            attrs.update(success_count="1", failure_count="1")
        else:
            raise ExportError(
                f"parallel '{node.name}': policy {type(policy).__name__} has no "
                "BT.CPP form (expected SuccessOnAll or SuccessOnOne)"
            )
    elif type(node) is py_trees.decorators.Retry:
        tag = "RetryUntilSuccessful"
        attrs["num_attempts"] = str(int(node.num_failures))
    elif type(node) is py_trees.decorators.Repeat:
        tag = "Repeat"
        attrs["num_cycles"] = str(int(node.num_success))
    elif type(node) is SimTimeout:
        tag = "Timeout"
        attrs["msec"] = _num(node.seconds * 1000.0)
        if node.failure:
            attrs["failure"] = node.failure
    elif type(node) is SimRate:
        tag = "Rate"
        attrs["hz"] = _num(1.0 / node.period)
    elif cls in _SIMPLE:
        tag = _SIMPLE[cls][0]
    elif cls in _LEAVES:
        tag = _LEAVES[cls][0]
    else:
        name = getattr(cls, "registry_name", "")
        entry = registry.lookup(name) if name else None
        params = getattr(node, "params", None)
        if entry is None or entry.kind != "behaviour" or not isinstance(params, BaseModel):
            raise ExportError(
                f"node '{node.name}' ({cls.__module__}.{cls.__qualname__}) has no "
                "BT.CPP form: expected a registered behaviour or a node of the "
                "inline tree grammar"
            )
        tag = name
        for key in type(params).model_fields:
            attrs[key] = encode(getattr(params, key))
    el = ET.Element(tag, attrs)
    for child in children:
        el.append(_element(child))
    return el


def _port_model(
    parent: ET.Element, name: str, kind: str, default: str | None, description: str
) -> None:
    attrs = {"name": name, "type": kind}
    if default is not None:
        attrs["default"] = default
    port = ET.SubElement(parent, "input_port", attrs)
    port.text = description or None


def nodes_model() -> ET.Element:
    """``<TreeNodesModel>``: every library behaviour (``Condition`` or ``Action``) with its
    ports (type, default, description from its params model), the custom node types and the
    BT.CPP nodes that carry an extra port."""
    model = ET.Element("TreeNodesModel")
    for bt_id, category in sorted({**_CUSTOM, **_EXTENDED}.items()):
        el = ET.SubElement(model, category, {"ID": bt_id})
        for port in _PORTS.get(bt_id, []):
            _port_model(el, *port)
    for entry in registry.all_entries():
        if entry.kind != "behaviour":
            continue
        factory = entry.entry_point
        category = (
            "Condition"
            if isinstance(factory, type) and issubclass(factory, Condition)
            else "Action"
        )
        el = ET.SubElement(model, category, {"ID": entry.name})
        for key, field in entry.params.model_fields.items():
            _port_model(
                el,
                key,
                _type_name(field.annotation),
                encode(field.get_default(call_default_factory=True)),
                field.description or "",
            )
    return model


def to_xml(
    root: py_trees.behaviour.Behaviour, tree_name: str | None = None, uids: bool = False
) -> str:
    """The tree as BT.CPP v4 XML: ``<root BTCPP_format="4">``, one ``<BehaviorTree>`` (ID
    ``tree_name``, default :func:`tree_id`) and the ``<TreeNodesModel>``. With ``uids`` every
    node carries BT.CPP's ``_uid`` metadata (1, 2, ... in document order), as in a ``.btlog``.

    Raises :class:`ExportError` for a node with no BT.CPP form."""
    registry.lookup("")  # the library registered (the nodes model lists it)
    tid = tree_name or tree_id(root)
    doc = ET.Element("root", {"BTCPP_format": FORMAT, "main_tree_to_execute": tid})
    bt = ET.SubElement(doc, "BehaviorTree", {"ID": tid})
    top = _element(root)
    if uids:
        for uid, el in enumerate(top.iter(), start=1):
            el.set("_uid", str(uid))
    bt.append(top)
    doc.append(ET.Comment(" the node types and their ports (for Groot2) "))
    doc.append(nodes_model())
    ET.indent(doc, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(doc, encoding="unicode") + "\n"


# ------------------------------------------------------------------------------ .btlog
_BTLOG_STATUS = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}
"""py_trees status -> BT.CPP ``NodeStatus`` (IDLE, RUNNING, SUCCESS, FAILURE)."""


class BtLog:
    """Status transitions of a tree in Groot2's ``.btlog`` format (BT.CPP's ``FileLogger2``):
    4 bytes little-endian XML length, the tree's XML with ``_uid`` metadata, 8 bytes first
    timestamp (microseconds; here 0, the episode's start), then one little-endian 64-bit word
    per transition: bits 0-44 the time since the first timestamp (microseconds of simulated
    time), bits 45-60 the node's ``_uid``, bits 61-63 its new status.

    Call :meth:`snapshot` after every tick (and once at the end); :meth:`to_bytes` gives the
    file."""

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        self.root = root
        self.nodes = preorder(root)
        self.xml = to_xml(root, uids=True)
        self._last = ["INVALID"] * len(self.nodes)
        self.transitions: list[tuple[int, int, int]] = []
        """``(t_usec, uid, status)`` in the order they happened."""

    def snapshot(self, t_s: float) -> None:
        """Record every node whose status changed since the last snapshot, at ``t_s``."""
        t_us = max(0, int(round(t_s * 1e6)))
        for i, node in enumerate(self.nodes):
            status = node.status.name
            if status != self._last[i]:
                self._last[i] = status
                self.transitions.append((t_us, i + 1, _BTLOG_STATUS[status]))

    def to_bytes(self) -> bytes:
        import struct

        xml = self.xml.encode("utf-8")
        words = [
            (t & ((1 << 45) - 1)) | (uid << 45) | (status << 61)
            for t, uid, status in self.transitions
        ]
        return (
            struct.pack("<i", len(xml))
            + xml
            + struct.pack("<q", 0)
            + struct.pack(f"<{len(words)}Q", *words)
        )


def read_btlog(data: bytes) -> tuple[str, int, list[tuple[int, int, int]]]:
    """A ``.btlog`` as ``(xml, first_timestamp_usec, [(t_usec, uid, status), ...])``."""
    import struct

    (n,) = struct.unpack_from("<i", data, 0)
    xml = data[4 : 4 + n].decode("utf-8")
    (first,) = struct.unpack_from("<q", data, 4 + n)
    body = data[12 + n :]
    words = struct.unpack(f"<{len(body) // 8}Q", body[: len(body) // 8 * 8])
    return xml, first, [(w & ((1 << 45) - 1), (w >> 45) & 0xFFFF, w >> 61) for w in words]


# ------------------------------------------------------------------------------ import
class _Parsed:
    """An XML document with the line of every element (``xml.parsers.expat``)."""

    def __init__(self, text: str | bytes, source: str) -> None:
        self.source = source
        self.lines: dict[int, int] = {}
        self._stack: list[ET.Element] = []
        self.root: ET.Element | None = None
        parser = expat.ParserCreate()
        parser.StartElementHandler = self._start
        parser.EndElementHandler = self._end
        parser.EntityDeclHandler = self._entity  # no entity expansion (billion laughs)
        self._parser = parser
        try:
            parser.Parse(text, True)
        except expat.ExpatError as exc:
            raise ScenarioError(
                f"{source} (line {exc.lineno}): malformed XML: {expat.ErrorString(exc.code)}"
            ) from None
        if self.root is None:
            raise ScenarioError(f"{source}: malformed XML: no root element")

    def _entity(self, name: str, *_: Any) -> None:
        raise ScenarioError(
            f"{self.source} (line {self._parser.CurrentLineNumber}): "
            f"entity declaration '{name}': expected none (not supported)"
        )

    def _start(self, tag: str, attrs: dict[str, str]) -> None:
        el = ET.Element(tag, attrs)
        self.lines[id(el)] = self._parser.CurrentLineNumber
        if self._stack:
            self._stack[-1].append(el)
        else:
            self.root = el
        self._stack.append(el)

    def _end(self, tag: str) -> None:
        self._stack.pop()


class _Importer:
    def __init__(self, parsed: _Parsed) -> None:
        self.p = parsed
        self.trees: dict[str, ET.Element] = {}
        self._expanding: list[str] = []

    def where(self, el: ET.Element, port: str | None = None) -> str:
        line = self.p.lines.get(id(el))
        what = f"<{el.tag}" + (f" name={el.get('name')!r}" if el.get("name") else "") + ">"
        if port is not None:
            what += (" attribute" if el.tag in ("root", "BehaviorTree") else " port") + f" '{port}'"
        return f"{self.p.source}: {what}" + (f" (line {line})" if line else "")

    def error(self, el: ET.Element, msg: str, port: str | None = None) -> ScenarioError:
        return ScenarioError(f"{self.where(el, port)}: {msg}")

    # ---------------------------------------------------------------------- document
    def document(self) -> Any:
        root = self.p.root
        assert root is not None
        if root.tag != "root":
            raise self.error(root, 'expected the document element <root BTCPP_format="4">')
        fmt = root.get("BTCPP_format")
        if fmt is not None and fmt != FORMAT:
            raise self.error(root, f'expected BTCPP_format="4", got {fmt!r}', "BTCPP_format")
        for el in root:
            if el.tag == "BehaviorTree":
                tid = el.get("ID")
                if not tid:
                    raise self.error(el, "expected an ID attribute")
                if tid in self.trees:
                    raise self.error(el, f"BehaviorTree ID {tid!r} is defined twice")
                self.trees[tid] = el
            elif el.tag not in ("TreeNodesModel", "include"):
                raise self.error(el, "expected <BehaviorTree> or <TreeNodesModel> under <root>")
            elif el.tag == "include":
                raise self.error(el, "<include> is not supported; expected the trees in one file")
        if not self.trees:
            raise self.error(root, "expected a <BehaviorTree ID=...>")
        main = root.get("main_tree_to_execute")
        if main is None:
            if len(self.trees) > 1:
                raise self.error(
                    root,
                    f"expected main_tree_to_execute (one of {', '.join(self.trees)})",
                    "main_tree_to_execute",
                )
            main = next(iter(self.trees))
        if main not in self.trees:
            raise self.error(
                root,
                f"no BehaviorTree {main!r}; expected one of {', '.join(self.trees)}",
                "main_tree_to_execute",
            )
        return self.subtree(main, root)

    def subtree(self, tid: str, at: ET.Element) -> Any:
        if tid in self._expanding:
            raise self.error(at, f"SubTree {tid!r} includes itself")
        bt = self.trees[tid]
        kids = list(bt)
        if len(kids) != 1:
            raise self.error(bt, f"expected exactly one root node, got {len(kids)}")
        self._expanding.append(tid)
        try:
            return self.node(kids[0])
        finally:
            self._expanding.pop()

    # ---------------------------------------------------------------------- nodes
    def node(self, el: ET.Element) -> Any:
        tag = el.tag
        ports = {k: v for k, v in el.attrib.items() if k not in _TOLERATED}
        if tag in ("Action", "Condition", "Control", "Decorator", "SubTree"):
            if "ID" not in ports:
                raise self.error(el, f"expected an ID attribute on <{tag}>")
            bt_id = ports.pop("ID")
            if tag == "SubTree":
                return self.subtree_node(el, bt_id, ports)
        else:
            bt_id = tag
        name = ports.pop("name", None)
        if name is not None and not name:
            raise self.error(el, "expected a non-empty name", "name")
        head = {"name": name} if name is not None else {}
        kids = list(el)
        if bt_id in _COMPOSITES or bt_id == "Parallel":
            if not kids:
                raise self.error(el, f"expected {bt_id} to have at least one child")
            children = [self.node(k) for k in kids]
            if bt_id == "Parallel":
                return {
                    "parallel": {
                        **head,
                        **self.parallel(el, ports, len(kids)),
                        "children": children,
                    }
                }
            self.no_ports(el, bt_id, ports, ())
            kind, memory = _COMPOSITES[bt_id]
            return {kind: {**head, "memory": memory, "children": children}}
        decorators = ("RetryUntilSuccessful", "Repeat", "Timeout", "Rate", *_SIMPLE_IDS)
        if bt_id in decorators:
            if len(kids) != 1:
                raise self.error(el, f"expected {bt_id} to have exactly one child, got {len(kids)}")
            body = {**head, **self.decorator(el, bt_id, ports), "child": self.node(kids[0])}
            kind = {
                "RetryUntilSuccessful": "retry",
                "Repeat": "repeat",
                "Timeout": "timeout",
                "Rate": "rate",
            }.get(bt_id) or _SIMPLE_IDS[bt_id]
            return {kind: body}
        if kids:
            raise self.error(el, f"expected the leaf {bt_id} to have no children")
        if bt_id in _LEAF_IDS:
            self.no_ports(el, bt_id, ports, ())
            return {_LEAF_IDS[bt_id]: head} if head else _LEAF_IDS[bt_id]
        entry = registry.lookup(bt_id)
        if entry is None or entry.kind != "behaviour":
            names = sorted(
                [
                    *_COMPOSITES,
                    "Parallel",
                    *decorators,
                    *_LEAF_IDS,
                    "SubTree",
                    *(e.name for e in registry.all_entries() if e.kind == "behaviour"),
                ]
            )
            raise self.error(el, f"unknown node ID {bt_id!r}; expected one of {', '.join(names)}")
        return {bt_id: {**head, **self.params(el, entry, ports)}}

    def subtree_node(self, el: ET.Element, tid: str, ports: dict[str, str]) -> Any:
        ports.pop("name", None)
        auto = ports.pop("_autoremap", "false")
        if ports:
            key = next(iter(ports))
            raise self.error(
                el,
                "port remapping is not supported (hybrid_nav trees share "
                "one blackboard); expected no ports",
                key,
            )
        if auto not in ("true", "false"):
            raise self.error(el, "expected true or false", "_autoremap")
        if tid not in self.trees:
            raise self.error(
                el, f"no BehaviorTree {tid!r}; expected one of {', '.join(self.trees)}", "ID"
            )
        if list(el):
            raise self.error(el, "expected SubTree to have no children")
        return self.subtree(tid, el)

    def no_ports(
        self, el: ET.Element, bt_id: str, ports: dict[str, str], allowed: tuple[str, ...]
    ) -> None:
        for key in ports:
            if key not in allowed:
                expected = ", ".join(("name", *allowed))
                raise self.error(el, f"unknown port of {bt_id}; expected {expected}", key)

    def integer(
        self,
        el: ET.Element,
        port: str,
        text: str | None,
        positive: bool = True,
        default: int | None = None,
    ) -> int:
        if text is None:
            if default is None:
                raise self.error(el, "expected this port (a positive integer)", port)
            return default
        try:
            value = int(text.strip())
        except ValueError:
            raise self.error(el, f"expected an integer, got {text!r}", port) from None
        if positive and value <= 0:
            raise self.error(el, f"expected a positive integer, got {text!r}", port)
        return value

    def number(self, el: ET.Element, port: str, text: str | None) -> float:
        if text is None:
            raise self.error(el, "expected this port (a positive number)", port)
        try:
            value = float(text.strip())
        except ValueError:
            raise self.error(el, f"expected a number, got {text!r}", port) from None
        if not value > 0 or value == float("inf"):
            raise self.error(el, f"expected a positive number, got {text!r}", port)
        return value

    def parallel(self, el: ET.Element, ports: dict[str, str], n: int) -> dict[str, Any]:
        self.no_ports(el, "Parallel", ports, ("success_count", "failure_count", "synchronise"))
        success = self.integer(el, "success_count", ports.get("success_count"), False, -1)
        failure = self.integer(el, "failure_count", ports.get("failure_count"), False, 1)
        if failure != 1:
            raise self.error(
                el,
                f"expected 1 (a py_trees parallel fails when one child fails), got {failure}",
                "failure_count",
            )
        if success == -1 or (success == n and n != 1):
            sync = ports.get("synchronise", "true")
            if sync not in ("true", "false"):
                raise self.error(el, f"expected true or false, got {sync!r}", "synchronise")
            return {"policy": "success_on_all", "synchronise": sync == "true"}
        if success == 1:
            return {"policy": "success_on_one"}
        raise self.error(
            el, f"expected -1 (all children), {n} (all) or 1 (one), got {success}", "success_count"
        )

    def decorator(self, el: ET.Element, bt_id: str, ports: dict[str, str]) -> dict[str, Any]:
        if bt_id == "RetryUntilSuccessful":
            self.no_ports(el, bt_id, ports, ("num_attempts",))
            return {"attempts": self.integer(el, "num_attempts", ports.get("num_attempts"))}
        if bt_id == "Repeat":
            self.no_ports(el, bt_id, ports, ("num_cycles",))
            return {"count": self.integer(el, "num_cycles", ports.get("num_cycles"))}
        if bt_id == "Timeout":
            self.no_ports(el, bt_id, ports, ("msec", "failure"))
            seconds = self.number(el, "msec", ports.get("msec")) / 1000.0
            out: dict[str, Any] = {"seconds": float(_num(seconds))}
            failure = ports.get("failure") or None
            if failure is not None:
                if failure not in FAILURE_CODES:
                    raise self.error(
                        el,
                        f"unknown failure code {failure!r}; expected one of "
                        f"{', '.join(FAILURE_CODES)}",
                        "failure",
                    )
                out["failure"] = failure
            return out
        if bt_id == "Rate":
            self.no_ports(el, bt_id, ports, ("hz",))
            return {"hz": self.number(el, "hz", ports.get("hz"))}
        self.no_ports(el, bt_id, ports, ())
        return {}

    def params(
        self, el: ET.Element, entry: registry.Entry, ports: dict[str, str]
    ) -> dict[str, Any]:
        fields = entry.params.model_fields
        for key in ports:
            if key not in fields:
                expected = ", ".join(("name", *fields)) if fields else "name (no parameters)"
                raise self.error(el, f"unknown port of {entry.name}; expected {expected}", key)
        values = {k: _decode(t) for k, t in ports.items()}
        for _ in range(len(values) + 1):
            try:
                entry.params.model_validate(values)
                return values
            except ValidationError as exc:
                err = exc.errors()[0]
                key = str(err["loc"][0]) if err["loc"] else next(iter(ports), "?")
                if key in ports and values[key] != ports[key]:
                    values[key] = ports[key]  # as text: a string port that reads as a number
                    continue
                kind = _type_name(fields[key].annotation) if key in fields else "?"
                msg = str(err["msg"]).removeprefix("Value error, ")
                raise self.error(
                    el, f"expected {kind} ({msg}), got {ports.get(key)!r}", key
                ) from None
        raise self.error(el, "port values do not validate")  # pragma: no cover


def parse_xml(text: str | bytes, source: str = "<memory>") -> Any:
    """BT.CPP v4 XML -> an inline-tree spec (``build_tree`` builds it).

    The main tree is ``main_tree_to_execute`` (or the only ``<BehaviorTree>``); ``<SubTree
    ID=...>`` nodes are expanded in place. Raises :class:`ScenarioError` (one line: file,
    element and line, port, what was expected)."""
    return _Importer(_Parsed(text, source)).document()


def load_xml(path: str | Path, source: str | None = None) -> Any:
    """Read a BT.CPP XML file into an inline-tree spec (see :func:`parse_xml`)."""
    path = Path(path)
    name = source or str(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{name}: cannot read file ({exc.strerror})") from None
    return parse_xml(data, name)


__all__ = [
    "FORMAT",
    "BtLog",
    "ExportError",
    "encode",
    "load_xml",
    "nodes_model",
    "parse_xml",
    "preorder",
    "read_btlog",
    "to_xml",
    "tree_id",
]
