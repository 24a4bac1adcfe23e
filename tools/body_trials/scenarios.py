"""Playing one scenario: a mode's tree in the lockstep simulator on the people course with scripted people.

The course's own people are taken away; the scenario's people stand where it puts them, relative to the car's start
(:func:`place`): ``ahead`` metres in front of the camera and ``left`` metres to its left.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import py_trees

from roverbt.common import keys
from roverbt.common.course import CourseMap, load_course
from roverbt.config import Config
from roverbt.hardware.sim.devices import Beep
from roverbt.hardware.sim.people import ScriptedPerson
from roverbt.lockstep import LockstepRunner, StopAfter
from roverbt.modes import get_mode

CAMERA_SETTLE_S = 1.0  # the modes raise the camera first (0.5 s): scripts start their events after this


def people_world(config: Config) -> CourseMap:
    """The configured course (default: ``people``) without its own people."""
    return dataclasses.replace(load_course(config.course.map or "people"), people=())


def start_pose(world: CourseMap) -> tuple[float, float, float]:
    """The car's start: the course's start on its lane's centre, unjittered."""
    return world.track.pose_at(world.start_s, world.lane_centre_offset(world.start_lane))


def place(world: CourseMap, config: Config, ahead: float, left: float = 0.0) -> tuple[float, float]:
    """The world point ``ahead`` metres in front of the camera at the car's start and ``left`` to its left."""
    x, y, yaw = start_pose(world)
    forward = config.camera.mount_x_m + ahead
    return (x + forward * math.cos(yaw) - left * math.sin(yaw), y + forward * math.sin(yaw) + left * math.cos(yaw))


def facing_car(world: CourseMap, offset_deg: float = 0.0) -> float:
    """The heading (degrees, world frame) of a person facing the car at its start, turned ``offset_deg`` to
    their left."""
    return math.degrees(start_pose(world)[2]) + 180.0 + offset_deg


@dataclass
class Sample:
    """One tick of a played scenario."""

    t: float
    command: tuple[float, float, float]
    car: tuple[float, float, float]
    person_seen: bool | None
    states: dict[str, Any] = field(default_factory=dict)


@dataclass
class Played:
    """A played scenario: the samples per tick, the buzzer's record and the run's summary."""

    samples: list[Sample]
    beeps: list[Beep]
    summary: dict[str, Any]
    people: list[ScriptedPerson]
    runner: LockstepRunner

    def states(self, key: keys.Key) -> list[tuple[float, Any]]:
        """(t, value) of a recorded state key per tick (None where unset)."""
        return [(s.t, s.states.get(key.path)) for s in self.samples]


def play(mode: str, config: Config, chassis: str,
         people: Sequence[ScriptedPerson | Mapping[str, Any]] | Callable[[LockstepRunner], Sequence[ScriptedPerson]],
         duration_s: float, seed: int, watch: Sequence[keys.Key] = (), options: dict[str, Any] | None = None,
         on_tick: Callable[[LockstepRunner], None] | None = None) -> Played:
    """Plays ``people`` for ``duration_s`` through mode ``mode``'s tree.

    Args:
        people: the people, or a function making them from the runner (people who react to the car).
        watch: blackboard keys recorded each tick (their values, unstamped).
        on_tick: also called after each tick (it may set ``runner.finished``).
    """
    spec = get_mode(mode)
    config = spec.configured(config)
    world = people_world(config)
    runner = LockstepRunner(spec, config, chassis, seed, start=start_pose(world), world=world, options=options,
                            stall_s=None)
    scripted = [runner.car.add_person(p) for p in (people(runner) if callable(people) else people)]
    reader = py_trees.blackboard.Client(name=f"{mode} scenario")
    for key in (keys.POSE, *watch):
        reader.register_key(key=key.path, access=py_trees.common.Access.READ)
    samples: list[Sample] = []

    def record(r: LockstepRunner) -> None:
        pose = keys.read(reader, keys.POSE)
        states = {}
        for key in watch:
            obs = keys.read(reader, key)
            states[key.path] = None if obs is None else obs.value
        samples.append(Sample(r.clock.now(), r.robot.last_command, r.car.vehicle.pose,
                              None if pose is None else pose.value is not None, states))
        if on_tick is not None:
            on_tick(r)

    summary = runner.run(StopAfter(duration_s=duration_s), record)
    return Played(samples, runner.car.buzzer.beeps, summary, scripted, runner)
