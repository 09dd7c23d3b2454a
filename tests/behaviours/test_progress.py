"""The progress watch: it finds approach and wander alternating without getting nearer (a real
recorded loop) and leaves steady progress alone; the lecture tree carries it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hybrid_nav.behaviours.progress import MakingProgress, ProgressParams, ProgressWatch

DATA = Path(__file__).parent / "data" / "progress_series.json"
TICK = 0.1


def replay(ticks: list[list[float | None]], params: ProgressParams | None = None) -> list[float]:
    """The times the watch fires, fed the approach's ticks as :class:`MakingProgress` feeds it."""
    watch = ProgressWatch(params)
    return [t for t, r in ticks if watch.observe(float(t), r, TICK)]


def series(name: str) -> dict:
    return json.loads(DATA.read_text())["series"][name]


def test_fires_on_a_real_recorded_loop():
    loop = series("loop")
    assert loop["success"] is False
    fired = replay(loop["ticks"])
    assert fired, "the recorded approach/wander loop went unnoticed"
    prm = ProgressParams()
    # not before the stall time has passed since the approach last got nearer
    assert fired[0] >= prm.stall_s


def test_quiet_on_a_real_episode_that_makes_progress():
    ok = series("progress")
    assert ok["success"] is True
    assert replay(ok["ticks"]) == []


def test_steady_approach_and_flicker_do_not_fire():
    # 60 s closing in at 5 cm/s, the landmark lost for 2 s every 5 s (alternation with progress)
    ticks = [
        [round(i * TICK, 2), None if (i // 20) % 5 == 4 else 6.0 - 0.005 * i] for i in range(600)
    ]
    assert replay(ticks) == []


def test_alternation_without_progress_fires_and_then_starts_afresh():
    prm = ProgressParams()
    ticks, t = [], 0.0
    for _ in range(40):  # 8 s of approach at 1.9 +- 0.2 m, then 3 s of wandering, again and again
        for k in range(80):
            ticks.append([round(t, 2), 1.9 + (0.2 if k % 7 == 0 else -0.05 * (k % 3))])
            t += TICK
        t += 3.0
    fired = replay(ticks, prm)
    assert len(fired) >= 2
    # each loop needs a full stall time again: the watch forgot the old best range
    assert all(b - a >= prm.stall_s for a, b in zip(fired, fired[1:], strict=False))


def test_an_approach_entered_once_is_not_a_loop():
    # a long approach that stalls (no wandering in between) is left to the approach timeout
    ticks = [[round(i * TICK, 2), 2.0] for i in range(1200)]
    assert replay(ticks) == []


def test_the_lecture_tree_has_the_condition_before_the_approach():
    from hybrid_nav.behaviours.trees import LectureParams, lecture_tree

    root = lecture_tree("lecture", LectureParams())
    seq = next(n for n in root.iterate() if n.name == "approach while in sight")
    assert [c.name for c in seq.children] == ["landmark in sight?", "making progress?", "approach"]
    assert isinstance(seq.children[1], MakingProgress)


@pytest.mark.slow
def test_a_big_table_is_reached_without_alternating():
    """The issue's 0.8 x 1.2 x 0.55 m table in the lecture world: the episode whose approach and
    wander alternated until the limit (the recorded loop) now docks and lifts the can."""
    from hybrid_nav.runner.episode import run_episode
    from hybrid_nav.scenario import load_scenario
    from tests.helpers import ROOT

    sc = load_scenario(ROOT / "scenarios" / "lecture.yaml")
    world = sc.world.model_copy(
        update={"table": sc.world.table.model_copy(update={"size": (0.8, 1.2, 0.55)})}
    )
    sc = sc.model_copy(update={"world": world})
    res = run_episode(sc, series("loop")["seed"], record_ticks=False)
    assert res.success, (res.failure, res.failure_detail)


def test_the_condition_keeps_the_approach_off_after_a_loop():
    """In a reactive selector (approach while in sight | wander), with the landmark seen 8 s at
    about 1.9 m then lost 3 s, again and again: the approach is cut off for ``away_s`` once the
    watch fires, and the episode counts it."""
    import py_trees
    from py_trees.common import Status

    from hybrid_nav.behaviours import reset_blackboard
    from hybrid_nav.behaviours.base import LibraryBehaviour
    from tests.behaviours.test_behaviours import FakeEpisode, landmark

    class Runs(LibraryBehaviour):
        def step(self) -> Status:
            return Status.RUNNING

    def script(t: float) -> dict:
        seen = (t % 11.0) < 8.0
        return {"landmark": landmark(0.0, 1.9) if seen else landmark()}

    ctx = FakeEpisode(script=script)
    reset_blackboard(ctx)
    try:
        prm = ProgressParams()
        from hybrid_nav.behaviours.perception import LandmarkInSight, TakeOmniPicture

        seq = py_trees.composites.Sequence(
            "approach while in sight",
            memory=False,
            children=[
                LandmarkInSight("landmark in sight?"),
                MakingProgress("making progress?", prm),
                Runs("approach"),
            ],
        )
        root = py_trees.composites.Sequence(
            "reach",
            memory=False,
            children=[
                TakeOmniPicture("take omni picture"),
                py_trees.composites.Selector("go", memory=False, children=[seq, Runs("wander")]),
            ],
        )
        tips = []
        for _ in range(1500):
            root.tick_once()
            tips.append((round(ctx.t, 2), root.tip().name, script(ctx.t)["landmark"].in_sight))
            ctx.t = round(ctx.t + 0.1, 6)
        fired = ctx.counters.get("no_progress", 0)
        assert fired >= 1
        # some ticks with the landmark in sight went to wander: the approach was kept off
        cut = [t for t, tip, seen in tips if seen and tip == "wander"]
        assert cut and cut[0] >= prm.stall_s
        assert any(tip == "approach" for t, tip, _ in tips if t > cut[0] + prm.away_s + 11.0)
    finally:
        reset_blackboard(None)
