"""Per-key blackboard access: each library behaviour's client registers only the keys it reads
or writes, and py_trees refuses a key a behaviour did not register."""

from __future__ import annotations

import inspect
from collections.abc import Iterator

import py_trees
import pytest
from py_trees.blackboard import ActivityType, Blackboard
from py_trees.common import Access, Status

from hybrid_nav.behaviours import KEYS, LibraryBehaviour, all_entries, make, reset_blackboard
from hybrid_nav.behaviours.base import FAILURE_KEYS


class _Sneaky(LibraryBehaviour):
    """Writes /landmark without declaring it (a bug the access control must catch)."""

    def step(self) -> Status:
        self.bb.set("/landmark", {"in_sight": False})
        return Status.SUCCESS


def _library() -> dict[str, type[LibraryBehaviour]]:
    return {
        e.name: e.entry_point
        for e in all_entries()
        if e.kind == "behaviour"
        and isinstance(e.entry_point, type)
        and issubclass(e.entry_point, LibraryBehaviour)
        and e.source == "hybrid_nav"
    }


def _access(node: LibraryBehaviour) -> dict[str, str]:
    client = node.bb
    return {**{k: "read" for k in client.read}, **{k: "write" for k in client.write}}


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    reset_blackboard(None)
    yield
    Blackboard.disable_activity_stream()
    reset_blackboard(None)


def test_writing_an_unregistered_key_is_access_denied() -> None:
    Blackboard.enable_activity_stream()
    node = _Sneaky("sneaky")
    with pytest.raises(
        AttributeError, match="client 'sneaky' does not have write access to '/landmark'"
    ):
        node.tick_once()
    denied = [
        a
        for a in Blackboard.activity_stream.data
        if a.activity_type == ActivityType.ACCESS_DENIED.value
    ]
    assert [(a.key, a.client_name) for a in denied] == [("/landmark", "sneaky")]
    assert Blackboard.get("/landmark") is None  # nothing was written


def test_reading_an_unregistered_key_is_access_denied() -> None:
    node = make("wait")  # reads /episode only
    with pytest.raises(AttributeError, match="does not have read/write access to '/percept'"):
        node.bb.get("/percept")
    with pytest.raises(AttributeError, match="does not have write access to '/episode'"):
        node.bb.set("/episode", None)  # read-only for every behaviour


def test_each_behaviour_registers_only_its_keys() -> None:
    library = _library()
    assert len(library) >= 15
    expected = {
        "take_omni_picture": {
            "/episode": "read",
            "/percept": "write",
            "/landmark": "write",
            "/sighting": "write",
            "/moved_at": "write",
        },
        "landmark_in_sight": {"/episode": "read", "/percept": "read"},
        "at_table": {"/episode": "read", "/percept": "read"},
        "wander": {
            "/episode": "read",
            "/percept": "read",
            "/sighting": "read",
            "/moved_at": "read",
            "/phase": "write",
            "/failure": "write",
            "/failure_detail": "write",
        },
        "approach": {"/episode": "read", "/percept": "read", "/phase": "write"},
        "dock": {
            "/episode": "read",
            "/percept": "write",
            "/landmark": "write",
            "/forward_landmark": "write",
            "/phase": "write",
            "/failure": "write",
            "/failure_detail": "write",
        },
        "verify_lift": {
            "/episode": "read",
            "/grasp_check": "write",
            "/phase": "write",
            "/failure": "write",
            "/failure_detail": "write",
        },
        "retreat": {"/episode": "read", "/phase": "write"},
        "wait": {"/episode": "read"},
        "stop_robot": {"/episode": "read"},
    }
    for name, want in expected.items():
        assert _access(make(name)) == want, name
    everything = {"/" + k for k in KEYS}
    for name, cls in library.items():
        got = _access(make(name))
        assert got == {
            k: "read" if a == Access.READ else "write" for k, a in cls.blackboard_access().items()
        }, name
        assert got["/episode"] == "read", name
        assert set(got) != everything, f"{name} registers every key"
        written = {k for k, a in got.items() if a == "write"}
        assert ("/phase" in written) == (cls.phase is not None), name
        fails = any("self.fail(" in line for line in _source(cls))
        assert set(FAILURE_KEYS) <= written if fails else not written & set(FAILURE_KEYS), name


def _source(cls: type) -> list[str]:
    """The source lines of ``cls`` and its package bases below LibraryBehaviour."""
    return [
        line
        for c in cls.__mro__
        if c.__module__.startswith("hybrid_nav.behaviours.") and c.__name__ != "LibraryBehaviour"
        for line in inspect.getsource(c).splitlines()
    ]


def test_a_tree_of_them_ticks_with_its_own_keys() -> None:
    """The built-in trees build with every client's keys known to the blackboard."""
    for tree in ("lecture", "charging"):
        root = make(tree)
        nodes = [n for n in root.iterate() if isinstance(n, LibraryBehaviour)]
        assert nodes
        for n in nodes:
            assert set(_access(n)) <= {
                *("/" + k for k in KEYS),
                "/sighting",
                "/moved_at",
                "/home_snapshot",
            }, n.name
        assert isinstance(root, py_trees.behaviour.Behaviour)
