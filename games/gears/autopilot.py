"""A computer player, as an input source: each frame it looks at the game and presses or
releases the keys bound to the actions, so the game reads it through its action map like a
person (and ``--record-input`` records it like one).

It starts a game from the title and heads for the nearest gear it can reach along a graph of
waypoints over the level (the ground, the ramp and plateau, the steps and terrace; the tower
and the pad need the platforms, which it leaves to people), turning the way it wants to go into
the movement keys relative to the camera. It turns to fight robots that come close (punching
when one is in front of it), jumps when it makes no progress, and plays again after a game
over.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from sinewy.core import App
from sinewy.input import ActionSource

from .bodies import Bodies
from .camera import CameraRig
from .enemies import Enemies
from .hero import HERO
from .pickups import SPOTS, Gears
from .world import Screen

TITLE_WAIT = 45  # frames the title is shown before it plays
OVER_WAIT = 90
# waypoints (x, floor y, z) and the straight walks between them
NODES = {
    "start": (0, 0, 8), "ramp_west": (6, 0, -1), "ramp_foot": (9, 0, 2.5),
    "ramp_mid": (9, 1.0, -1.5), "plateau_edge": (9, 2.0, -6), "plateau": (9, 2.0, -9),
    "plateau_corner": (12, 2.0, -12), "east": (12, 0, 4), "east_south": (15, 0, 8),
    "east_north": (15.5, 0, -5), "corner": (15, 0, -15), "south": (3, 0, 14),
    "middle_west": (-2, 0, 5), "by_wall": (-2.5, 0, -3), "before_steps": (-2, 0, -5),
    "steps_foot": (1.2, 0, -9), "on_steps": (-2.5, 1.65, -9), "terrace_edge": (-5.5, 2.2, -9),
    "terrace": (-9, 2.2, -9), "terrace_corner": (-12, 2.2, -12), "north": (0, 0, -13),
    "north_west": (-2, 0, -14), "west": (-8, 0, 3), "far_west": (-14, 0, 4),
}
EDGES = [("start", "ramp_west"), ("start", "south"), ("start", "middle_west"),
         ("ramp_west", "ramp_foot"), ("ramp_foot", "ramp_mid"), ("ramp_mid", "plateau_edge"),
         ("plateau_edge", "plateau"), ("plateau", "plateau_corner"), ("ramp_foot", "east"),
         ("east", "east_south"), ("east_south", "east_north"), ("east_north", "corner"),
         ("middle_west", "by_wall"), ("by_wall", "before_steps"), ("ramp_west", "before_steps"),
         ("before_steps", "steps_foot"), ("steps_foot", "on_steps"),
         ("on_steps", "terrace_edge"), ("terrace_edge", "terrace"),
         ("terrace", "terrace_corner"), ("steps_foot", "north"), ("north", "north_west"),
         ("middle_west", "west"), ("west", "far_west")]
ARRIVED = 0.6  # m from a waypoint (across) counts as there
PUNCH_RANGE = 1.4  # m to a robot the hero faces: it punches
THREAT = 5.0  # m: a robot this close is fought before gears are gathered


class Autopilot(ActionSource):
    """Plays the game of ``app`` (see the module docstring)."""

    def __init__(self, app: App) -> None:
        super().__init__(app)
        self.names = list(NODES)
        self.points = np.array([NODES[n] for n in self.names], float)
        self.links: dict[str, list[str]] = {n: [] for n in self.names}
        for a, b in EDGES:
            self.links[a].append(b)
            self.links[b].append(a)
        self.path: list[str] = []
        self.target: int | None = None  # the gear it goes for
        self.stuck = 0
        self.best = math.inf

    def decide(self) -> list[str]:
        app = self.app
        screen = app.state(Screen)
        from .world import Game

        steps = app.resource(Game).steps
        tapped = self.control("start") in self.held
        if screen is Screen.TITLE:
            return ["start"] if steps > TITLE_WAIT and not tapped else []
        if screen is Screen.GAME_OVER:
            self.path, self.target = [], None
            return ["start"] if steps > OVER_WAIT and not tapped else []
        if screen is not Screen.PLAYING:
            return []
        bodies = app.resource(Bodies)
        feet = bodies.feet[HERO]
        keys = []
        threat = self._threat(bodies)
        if threat is not None:  # a robot close by: turn to it and punch when it faces it
            to = threat - feet
            to[1] = 0.0
            distance = float(np.linalg.norm(to))
            facing = float(to @ bodies.forward(HERO)) > 0.8 * distance
            if distance < PUNCH_RANGE and facing and self.control("punch") not in self.held:
                return ["punch"]
            return self._moves(to / max(distance, 1e-9)) if distance > 0.9 or not facing \
                else []
        goal = self._goal(feet)
        if goal is None:
            return keys
        to = goal - feet
        to[1] = 0.0
        distance = float(np.linalg.norm(to))
        if distance < self.best - 0.05:
            self.best, self.stuck = distance, 0
        else:
            self.stuck += 1
        if self.stuck > 40 and bodies.chars.grounded[HERO]:
            keys.append("jump")
        if self.stuck > 160:  # lost: plan again from where it is
            self.path, self.target, self.stuck, self.best = [], None, 0, math.inf
        return keys + self._moves(to / max(distance, 1e-9))

    def _moves(self, direction: np.ndarray) -> list[str]:
        """The movement keys nearest ``direction`` in the camera's frame (eight ways)."""
        forward, right = self.app.resource(CameraRig).ground_axes()
        ahead, side = float(direction @ forward), float(direction @ right)
        keys = []
        if ahead > 0.38:
            keys.append("forward")
        elif ahead < -0.38:
            keys.append("back")
        if side > 0.38:
            keys.append("right")
        elif side < -0.38:
            keys.append("left")
        return keys

    def _goal(self, feet: np.ndarray) -> np.ndarray | None:
        """The next waypoint towards the nearest gear there is (planning when needed), then
        the gear itself."""
        gears = self.app.resource(Gears)
        if self.target is not None and not gears.there[self.target]:
            self.target, self.path = None, []
        while self.path:
            point = np.array(NODES[self.path[0]], float)
            if math.hypot(*(point - feet)[[0, 2]]) > ARRIVED:
                return point
            self.path.pop(0)
            self.best, self.stuck = math.inf, 0
        if self.target is not None:
            return np.array(SPOTS[self.target], float)
        spots = {}  # each gear there is by the waypoint nearest it, on its floor
        for k in np.flatnonzero(gears.there):
            node = self._nearest(np.array(SPOTS[k], float))
            gap = self.points[self.names.index(node)] - SPOTS[k]
            if abs(gap[1]) < 0.3 and math.hypot(gap[0], gap[2]) < 4.0:
                spots.setdefault(node, int(k))
        if not spots:
            return None
        self.path = self._route(self._nearest(feet), set(spots))
        if not self.path:
            return None
        self.target = spots[self.path[-1]]
        return np.array(NODES[self.path[0]], float)

    def _nearest(self, point: np.ndarray) -> str:
        gap = (self.points - point) * (1.0, 3.0, 1.0)  # another floor is farther than it looks
        return self.names[int(np.argmin(np.einsum("ij,ij->i", gap, gap)))]

    def _route(self, start: str, goals: set[str]) -> list[str]:
        """The shortest walk from ``start`` to the nearest of ``goals`` (Dijkstra)."""
        queue, seen = [(0.0, start, [start])], set()
        while queue:
            cost, node, path = heapq.heappop(queue)
            if node in goals:
                return path
            if node in seen:
                continue
            seen.add(node)
            here = np.array(NODES[node], float)
            for other in self.links[node]:
                step = float(np.linalg.norm(np.array(NODES[other], float) - here))
                heapq.heappush(queue, (cost + step, other, [*path, other]))
        return []

    def _threat(self, bodies: Bodies) -> np.ndarray | None:
        """The feet of the nearest robot standing within ``THREAT`` m on the hero's floor."""
        enemies = self.app.resource(Enemies)
        if not len(enemies):
            return None
        rel = bodies.feet[1:len(enemies) + 1] - bodies.feet[HERO]
        near = np.hypot(rel[:, 0], rel[:, 2])
        near[(np.abs(rel[:, 1]) > 1.0) | (enemies.down > 0)] = np.inf
        k = int(np.argmin(near))
        return bodies.feet[k + 1].copy() if near[k] < THREAT else None
