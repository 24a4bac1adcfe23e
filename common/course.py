"""The course map: the road loop, its markings, props and parking area, loaded from one YAML file.

The simulator builds its world from it; the controller reads from it only the prior it needs (where a
slot lies from its sign, the obstacles around the slot) and finds everything else by perception and odometry.

A course may also list scripted ``people`` (see ``roverbt/common/courses/people.yaml``). They are kept here as
raw data, checked only to be a list of mappings: the simulator parses each one when it builds its world
(:meth:`roverbt.hardware.sim.people.ScriptedPerson.from_dict`, which documents the entries), and reports a bad
one as a :class:`CourseError` naming the file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from roverbt.common.road_classes import LIGHT_STATES
from roverbt.common.track import Track

PROP_TYPES = ("crosswalk", "traffic_light", "sign")
SIGN_KINDS = ("go", "right", "park")


@dataclass(frozen=True)
class SlotPrior:
    """What the controller may know of a parking slot beforehand: where it lies from its sign and what stands
    around it. Everything else (where the sign is, where the car is) comes from perception and odometry.

    Attributes:
        kind: ``parallel`` or ``perpendicular``.
        from_sign: the slot centre from the park sign's foot, (along the road, to its left), m.
        length: the slot along the parked car's heading, m.
        width: the slot across it, m.
        lane_offset: the slot centre's distance from the arrival lane's centre line, m.
        parked_car: (length, width) of the cars parked beside the slot.
        gap: between the slot's end and a parked car beyond it, m.
        wall: thickness of the kerb or end wall, m.
    """

    kind: str
    from_sign: tuple[float, float]
    length: float
    width: float
    lane_offset: float
    parked_car: tuple[float, float]
    gap: float
    wall: float


class CourseError(ValueError):
    """A course map that cannot be used; the message says what is wrong."""


@dataclass(frozen=True)
class Branch:
    """A one-way road that leaves the loop to the right and joins it again further on.

    Its reference line is its own yellow edge line (on the driver's left, like the loop's): it leaves the loop's
    yellow line at ``from_s`` tangentially, crosses the loop's lanes, and merges into the loop's yellow line at
    ``to_s``. The lane lies to the line's right.

    Attributes:
        name: the branch's name in the course file.
        path: its yellow line as an open path.
        from_s: where it leaves the loop (arc length along the loop's yellow line).
        to_s: where it joins the loop again.
        lanes: lanes to the line's right (one: a white edge line bounds it).
    """

    name: str
    path: Track
    from_s: float
    to_s: float
    lanes: int = 1


@dataclass(frozen=True)
class CrosswalkPrior:
    """What the controller may know of a crosswalk beforehand: its length along the road and where its stop
    line lies (the crosswalk itself, and so the stop line, is found by the detector).

    Attributes:
        length: the zebra's length along the road, m.
        stop_line_before: from the stop line's near edge to the zebra's near edge, m (0: no stop line).
    """

    length: float
    stop_line_before: float


@dataclass
class CourseMap:
    """A loaded world. ``track`` is the yellow edge line; lanes lie to its right (inside the loop)."""

    name: str
    mat_size: tuple[float, float]
    colors: dict[str, tuple[int, int, int]]
    track: Track
    lane_width: float
    lanes: int
    yellow_width: float
    centre_line: dict[str, float]
    inner_edge_width: float
    outer_margin: float
    inner_margin: float
    start_s: float
    start_lane: int
    props: list[dict[str, Any]] = field(default_factory=list)
    parking: dict[str, Any] = field(default_factory=dict)
    light_cycle: tuple[float, float] = (6.0, 8.0)
    light_script: tuple[tuple[float, str], ...] = ()
    branches: tuple[Branch, ...] = ()
    trials: dict[str, Any] = field(default_factory=dict)
    people: tuple[dict[str, Any], ...] = ()  # scripted people, raw (parsed by the simulator)
    source: str = ""  # the file it was loaded from (for messages)

    def light_state(self, t: float) -> str:
        """The traffic light's state at sim time ``t``: the script's latest entry, else the timed cycle
        (``"red"`` for ``red_s``, then ``"green"`` for ``green_s``)."""
        if self.light_script:
            return light_at(self.light_script, t)
        red, green = self.light_cycle
        return "red" if (t % (red + green)) < red else "green"

    def lane_centre_offset(self, lane: int = 0) -> float:
        """Lateral offset of lane ``lane``'s centre from the yellow line (negative: to its right)."""
        return -(lane + 0.5) * self.lane_width

    @property
    def road_inner_edge(self) -> float:
        """Lateral offset of the road's inside edge (asphalt ends there)."""
        return -self.lanes * self.lane_width - self.inner_margin

    @property
    def road_outer_edge(self) -> float:
        return self.outer_margin

    def props_of(self, kind: str) -> list[dict[str, Any]]:
        return [p for p in self.props if p["type"] == kind]

    def slot_frame(self, kind: str) -> tuple[float, float, float]:
        """World pose of a parking slot's frame: its centre, x along the road's direction of travel.

        Raises:
            CourseError: when the world has no slot of that kind.
        """
        slot = self.parking.get(kind)
        if not slot:
            raise CourseError(f"world {self.name!r} has no {kind} parking slot")
        return self.track.pose_at(float(slot["s"]), float(slot["lateral"]))

    def slot_prior(self, kind: str) -> SlotPrior:
        """The prior of slot ``kind``, measured from the course's park sign.

        Raises:
            CourseError: the course has no such slot, or no park sign.
        """
        self.slot_frame(kind)
        slot = self.parking[kind]
        signs = [p for p in self.props if p["type"] == "sign" and p.get("kind") == "park"]
        if not signs:
            raise CourseError(f"course {self.name!r} has no park sign to find its {kind} slot by")
        sign = signs[0]
        along = (float(slot["s"]) - sign["s"]) % self.track.length
        left = float(slot["lateral"]) - float(sign.get("lateral", 0.0))
        car = self.parking.get("parked_car") or {}
        return SlotPrior(kind, (along, left), float(slot["length"]), float(slot["width"]),
                         abs(float(slot["lateral"]) - self.lane_centre_offset(self.start_lane)),
                         (float(car.get("length", 0.32)), float(car.get("width", 0.26))),
                         float(self.parking.get("gap", 0.02)), float(self.parking.get("wall", 0.05)))

    def crosswalk_prior(self) -> CrosswalkPrior:
        """The first crosswalk's length and stop-line offset.

        Raises:
            CourseError: the course has no crosswalk.
        """
        crossings = self.props_of("crosswalk")
        if not crossings:
            raise CourseError(f"course {self.name!r} has no crosswalk")
        xw = crossings[0]
        stop = xw.get("stop_line") or {}
        before = float(stop["distance"]) + float(stop["width"]) if stop else 0.0
        return CrosswalkPrior(float(xw.get("length", 0.3)), before)

    def slot_size(self, kind: str) -> tuple[float, float]:
        """(length, width) of a slot: along and across the parked car."""
        slot = self.parking[kind]
        return float(slot["length"]), float(slot["width"])


def light_at(script: tuple[tuple[float, str], ...], t: float) -> str:
    """The state of the last ``(time, state)`` entry at or before ``t`` (the first entry's before it)."""
    state = script[0][1]
    for at, s in script:
        if at <= t:
            state = s
    return state


def light_script(value: Any, where: str) -> tuple[tuple[float, str], ...]:
    """A traffic-light script from ``[[time_s, state], ...]`` with times rising and states red / green.

    Raises:
        CourseError: when the entries are malformed.
    """
    try:
        script = tuple((float(t), str(s)) for t, s in value)
    except (TypeError, ValueError):
        raise CourseError(f"{where}: the light script must be a list of [time_s, state] pairs") from None
    if not script or any(s not in LIGHT_STATES for _, s in script):
        raise CourseError(f"{where}: light script states must be one of {LIGHT_STATES}")
    if any(b[0] < a[0] for a, b in zip(script, script[1:], strict=False)):
        raise CourseError(f"{where}: light script times must rise")
    return script



def default_course_path() -> Path:
    return builtin_course_path("default")


def builtin_course_path(name: str) -> Path:
    """The file of a course shipped with roverbt (``default``, ``self-driving``, ``people``)."""
    return Path(str(resources.files("roverbt.common") / "courses" / f"{name}.yaml"))


def builtin_courses() -> tuple[str, ...]:
    folder = resources.files("roverbt.common") / "courses"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml")))


def course_path(value: str | Path | None) -> Path:
    """A course file from a path, the name of a built-in course, or None (the default course)."""
    if value is None:
        return default_course_path()
    if isinstance(value, str) and value in builtin_courses() and not Path(value).exists():
        return builtin_course_path(value)
    return Path(value)


def _branch(track: Track, entry: Any, where: str) -> Branch:
    name = str(entry.get("name", "branch"))
    from_s = float(entry["from_s"]) % track.length
    pieces = [tuple(p) for p in entry["pieces"]]
    try:
        path = Track(track.pose_at(from_s), pieces, closed=False)
    except ValueError as exc:
        raise CourseError(f"{where}: branch {name!r}: {exc}") from None
    x, y, heading = path.pose_at(path.length)
    (to_s,), (lateral,) = track.project(np.array([[x, y]]))
    joined = track.pose_at(float(to_s))
    turn = (heading - joined[2] + math.pi) % (2 * math.pi) - math.pi
    if abs(float(lateral)) > 0.01 or abs(turn) > math.radians(2.0):
        raise CourseError(f"{where}: branch {name!r} must end on the loop's yellow line and along it; it ends "
                          f"{abs(float(lateral)):.3f} m off it, {math.degrees(turn):+.1f} degrees across it")
    return Branch(name, path, from_s, float(to_s), int(entry.get("lanes", 1)))


def _rgb(value: Any, name: str) -> tuple[int, int, int]:
    if not (isinstance(value, list | tuple) and len(value) == 3 and all(0 <= int(c) <= 255 for c in value)):
        raise CourseError(f"colour {name!r} must be three numbers 0..255")
    return int(value[0]), int(value[1]), int(value[2])


def load_course(path: str | Path | None = None) -> CourseMap:
    """Loads a world description.

    Args:
        path: a YAML file, the name of a built-in course (``default``, ``self-driving``, ``people``), or None for
            the default.

    Raises:
        CourseError: unreadable file or a missing / malformed entry.
    """
    path = course_path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise CourseError(f"cannot read world file {path}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise CourseError(f"world file {path} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise CourseError(f"world file {path} must hold a mapping")
    try:
        road = data["road"]
        loop = road["loop"]
        track = Track.rounded_rectangle(tuple(loop["centre"]), tuple(loop["size"]), float(loop["corner_radius"]),
                                        bool(loop.get("clockwise", True)))
        colors = {k: _rgb(v, k) for k, v in data["colors"].items()}
        for needed in ("floor", "mat", "backdrop", "asphalt", "yellow", "white"):
            if needed not in colors:
                raise CourseError(f"world file {path}: colours lack {needed!r}")
        props = list(data.get("props") or [])
        for prop in props:
            if prop.get("type") not in PROP_TYPES:
                raise CourseError(f"world file {path}: prop type {prop.get('type')!r} is not one of {PROP_TYPES}")
            if prop["type"] == "sign" and prop.get("kind") not in SIGN_KINDS:
                raise CourseError(f"world file {path}: sign kind {prop.get('kind')!r} is not one of {SIGN_KINDS}")
            prop["s"] = float(prop["s"]) % track.length
        people = data.get("people") or []
        if not isinstance(people, list) or not all(isinstance(p, dict) for p in people):
            raise CourseError(f"world file {path}: people must be a list of people, each a mapping with a path")
        start = data.get("start") or {}
        branches = tuple(_branch(track, b, f"world file {path}") for b in data.get("branches") or [])
        return CourseMap(
            name=str(data.get("name", path.stem)),
            mat_size=(float(data["mat"]["size"][0]), float(data["mat"]["size"][1])),
            colors=colors,
            track=track,
            lane_width=float(road["lane_width"]),
            lanes=int(road.get("lanes", 2)),
            yellow_width=float(road["yellow_width"]),
            centre_line={k: float(v) for k, v in road["centre_line"].items()},
            inner_edge_width=float(road.get("inner_edge_width", 0.0)),
            outer_margin=float(road.get("outer_margin", 0.03)),
            inner_margin=float(road.get("inner_margin", 0.03)),
            start_s=float(start.get("s", 0.0)),
            start_lane=int(start.get("lane", 0)),
            props=props,
            parking=dict(data.get("parking") or {}),
            light_cycle=(float((data.get("traffic_light") or {}).get("red_s", 6.0)),
                         float((data.get("traffic_light") or {}).get("green_s", 8.0))),
            light_script=light_script((data.get("traffic_light") or {})["script"], f"world file {path}")
            if (data.get("traffic_light") or {}).get("script") else (),
            branches=branches,
            trials=dict(data.get("trials") or {}),
            people=tuple(dict(p) for p in people),
            source=str(path),
        )
    except CourseError:
        raise
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise CourseError(f"world file {path} is malformed: {type(exc).__name__}: {exc}") from None
