"""The ``wander`` behaviour's parameters, shared by its strategies (``Wander.Params``)."""

from __future__ import annotations

from pydantic import Field

from hybrid_nav.behaviours.registry import BehaviourParams


class Params(BehaviourParams):
    # named as the other behaviours' nested ``Params`` (messages, the docs, the JSON schema)
    __qualname__ = "Wander.Params"

    speed: float = Field(0.6, gt=0, le=1, description="normalised forward speed in the open")
    turn: float = Field(0.2, ge=0, le=1, description="largest normalised random turn rate")
    avoid_distance_m: float = Field(
        0.6, gt=0, description="turn away from obstacles nearer than this")
    turn_period_s: float = Field(
        3.0, gt=0, description="sim seconds between random turn changes")
    escape_s: float = Field(1.0, gt=0, description="back-off time after a bump")
    max_seconds: float | None = Field(
        120.0, gt=0, description="wandering before LANDMARK_NOT_FOUND (per docking "
        "attempt, and afresh after each look-alike told apart)")
    search: bool = Field(
        True, description="let a searching approach controller look for a lost landmark")
    search_stall_s: float = Field(
        4.0, gt=0, description="take the wheel back from the controller's search when "
        "the wheel odometry moved less than search_stall_m in this long")
    search_stall_m: float = Field(0.3, ge=0, description="see search_stall_s")
    follow_walls: bool = Field(True, description="patrol along walls (kept on the right)")
    follow_distance_m: float = Field(
        0.6, gt=0, description="gap kept to a followed wall (side rays)")
    follow_max_s: float = Field(
        20.0, gt=0, description="break off across the room after following this long")
    break_off_s: float = Field(
        6.0, gt=0, description="how long a break-off leg ignores walls on the side")
    explore: bool = Field(
        True, description="head for places not visited lately (odometry-frame search map)")
    replan_s: float = Field(1.0, gt=0, description="sim seconds between path re-plans")
    lookahead_m: float = Field(0.6, gt=0, description="pure-pursuit lookahead on the path")
    goal_tolerance_m: float = Field(0.4, gt=0, description="a goal this near is reached")
    stuck_s: float = Field(
        5.0, gt=0, description="give up a goal after this long without getting nearer")
    stuck_patrol_s: float = Field(
        3.0, ge=0, description="then patrol this long before the next goal")
    explore_stop_m: float = Field(
        0.35, gt=0, description="exploring: turn away when the path runs into something "
        "this near (the map keeps paths clear, so nearer than avoid_distance_m)")
    ring_bonus_m: float = Field(
        2.0, ge=0, description="preference (m of path) for goals 1-2.2 m from obstacles")
    forget_s: float = Field(
        60.0, gt=0, description="a place visited this long ago is worth visiting again")
    return_m: float = Field(
        2.0, gt=0, description="radius of the circle round a lost landmark's sighting")
    return_step_deg: float = Field(
        35.0, gt=0, description="step round that circle, either side of the seen line")
    relocalise: bool = Field(
        True, description="forget the map and the last sighting when the range rays "
        "contradict the map (the robot was moved without its odometry knowing)")



WanderParams = Params
"""The ``wander`` behaviour's parameters (``Wander.Params``)."""
