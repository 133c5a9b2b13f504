"""``sinewy view FILE``: the character viewer.

    sinewy view hero.snw                        # a window (needs a display)
    sinewy view hero.fbx --crowd 25             # an FBX is converted into a cache first
    sinewy view robot.glb --clip Dance          # so is a glTF/GLB (sinewy-gltf)
    sinewy view hero.snw --record out.gif --cycle 1.5 --frames 150   # headless, recorded

An orbit camera frames the character (or a grid of ``--crowd N`` copies, each at its own clip
time). The clips are listed at the start, the rest pose last. Keys (with sinewy-input): 1..9
pick a clip, N / P the next or previous, each switch a crossfade; + / - change the speed, space
pauses, B shows the bones, the arrows orbit, W / S zoom. ``--cycle S`` moves to the next clip
every S seconds (for recordings). ``--blend`` (a blend space of the asset's clips, a layer,
look-at) or ``--graph FILE.toml`` plays a graph, with parameter keys (``viewgraph``).

The viewer watches its file (``sinewy.core.watch``): a changed ``.snw`` is shown again, a
changed ``.fbx``/``.glb``/``.gltf`` is converted again into the cache first; the characters stay
where they are, on the clip of the same name at its time, and the clip list follows the file.
A file that does not load keeps the one shown and says why once.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .animator import Animator
from .clips import AnimError, find_clip
from .skinning import mesh_positions

KEYS = {"next": ["n"], "previous": ["p"], "faster": ["equal", "kp_add"],
        "slower": ["minus", "kp_subtract"], "pause": ["space"], "bones": ["b"],
        "orbit_left": ["left"], "orbit_right": ["right"], "orbit_up": ["up"],
        "orbit_down": ["down"], "zoom_in": ["w"], "zoom_out": ["s"],
        **{f"clip_{n}": [str(n)] for n in range(1, 10)}}


def add_view_command(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sinewy view``."""
    view = subparsers.add_parser("view", help="show a character: clips, crossfades, a crowd",
                                 description=__doc__.splitlines()[0])
    view.add_argument("file", type=Path,
                      help="a .snw file (or an .fbx/.glb/.gltf, converted into a cache)")
    view.add_argument("--clip", help="the clip to start with: name, unique part or index")
    view.add_argument("--crowd", type=_count, default=1, metavar="N",
                      help="N copies, each at its own clip time (default 1)")
    view.add_argument("--speed", type=_finite, default=1.0, help="playback speed (default 1)")
    view.add_argument("--crossfade", type=_seconds, default=0.3, metavar="S",
                      help="seconds of each clip switch's crossfade (default 0.3)")
    view.add_argument("--cycle", type=_seconds, default=0.0, metavar="S",
                      help="switch to the next clip every S seconds (default: never)")
    view.add_argument("--bones", action="store_true", help="start with the bone overlay on")
    view.add_argument("--blend", action="store_true",
                      help="play a blend space of the clips with a layer and look-at (keys ] [ "
                      "L M)")
    view.add_argument("--graph", type=Path, metavar="FILE.toml",
                      help="play the animation graph of FILE.toml (keys ] [ L M)")
    view.add_argument("--skinning", choices=("gpu", "cpu"), default="gpu",
                      help="skin on the GPU (compute shaders) or with numpy")
    view.add_argument("--headless", action="store_true", help="no window (implied by --record)")
    view.add_argument("--record", type=Path, metavar="OUT",
                      help="record the frames to OUT.gif (or the last to OUT.png), headless")
    view.add_argument("--frames", type=_count, metavar="N",
                      help="stop after N frames (default with --record: 150)")
    view.add_argument("--size", default="640x480", metavar="WxH", help="frame size")
    view.add_argument("--input-script", type=Path, metavar="FILE",
                      help="play the timed key presses of FILE (sinewy-input's script format)")
    view.set_defaults(func=view_command)


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def _seconds(text: str) -> float:
    value = _finite(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected seconds >= 0, got {text!r}")
    return value


def _count(text: str) -> int:
    value = int(text) if text.isdigit() else -1
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def view_command(options: argparse.Namespace) -> int:
    """Run the viewer; 2 with a one-line message on bad input."""
    try:
        app = build_viewer(options)
    except ImportError as error:
        print(f"sinewy view: the viewer draws through sinewy-render ({error}): pip install "
              "'sinewy-anim[render]'", file=sys.stderr)
        return 2
    except (AnimError, OSError, ValueError) as error:
        print(f"sinewy view: {' '.join(str(error).split())}", file=sys.stderr)
        return 2
    frames = options.frames or (150 if options.record else None)
    start = time.perf_counter()
    app.run(frames=frames)
    seconds, done = max(time.perf_counter() - start, 1e-9), app.time.frame
    print(f"view: {done} frames in {seconds:.2f} s: {done / seconds:.1f} FPS "
          f"({'headless' if app.headless else 'window'})")
    return 0


def snw_for(path: Path) -> Path:
    """``path`` itself for a ``.snw``; an ``.fbx``, ``.glb`` or ``.gltf`` converted (once per
    content) into the user cache folder (``$XDG_CACHE_HOME/sinewy/view``)."""
    if not path.is_file():
        raise AnimError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix not in (".fbx", ".glb", ".gltf"):
        return path
    distribution = "sinewy-fbx" if suffix == ".fbx" else "sinewy-gltf"
    try:
        from sinewy.offline.errors import ConvertError  # either front-end's errors

        if suffix == ".fbx":
            from sinewy.fbx.convert import convert_file
        else:
            from sinewy.gltf.convert import convert_file
    except ImportError:
        raise AnimError(f"{path}: viewing a {suffix} needs {distribution} (pip install "
                        f"{distribution}), or convert it first") from None
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "sinewy" / "view"
    cache.mkdir(parents=True, exist_ok=True)
    name = hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:12]
    out = cache / f"{path.stem}-{name}.snw"
    try:
        report = convert_file(path, out, use_cache=True)
    except ConvertError as error:
        raise AnimError(str(error)) from None
    if not report.get("cached"):
        print(f"sinewy view: converted {path} into {out}")
    return out


@dataclass
class Viewer:
    """Resource: the viewer's state (clip list, playback, camera orbit, bone overlay)."""

    instances: list[Any]
    entries: list[tuple[str, Any]]  # (label, clip or None for the rest pose)
    current: int
    crossfade: float
    cycle: float
    target: np.ndarray
    distance: float
    overlay: Any
    camera: Any
    speed: float = 1.0
    paused: bool = False
    yaw: float = 0.5
    pitch: float = 0.25
    since_switch: float = 0.0
    log: list[str] = field(default_factory=list)

    def switch(self, index: int) -> None:
        """Crossfade every instance to entry ``index`` (each at its own time)."""
        self.current = index % len(self.entries)
        label, clip = self.entries[self.current]
        for k, instance in enumerate(self.instances):
            offset = 0.0 if clip is None else clip.duration * k / len(self.instances)
            instance.animator.play(clip, crossfade=self.crossfade, time=offset)
        self.since_switch = 0.0
        self.say(f"clip {self.current + 1}: {label}")

    def reloaded(self) -> None:
        """After the file was reloaded (the instances respawned): the clip list of the new
        asset, on the entry of the clip playing."""
        animator = self.instances[0].animator if self.instances else None
        playing = None if animator is None or animator.clip is None else animator.clip.name
        self.entries = _entries(self.instances[0].loaded.asset) if self.instances else \
            self.entries
        self.current = next((k for k, (_, clip) in enumerate(self.entries)
                             if clip is not None and clip.name == playing), len(self.entries) - 1)
        self.say("reloaded; clips: " + ", ".join(
            f"{n + 1} {label}" for n, (label, _) in enumerate(self.entries)))

    def set_speed(self, speed: float) -> None:
        """Playback speed of every instance (0 while paused)."""
        self.speed = speed
        for instance in self.instances:
            instance.animator.speed = 0.0 if self.paused else speed

    def say(self, text: str) -> None:
        """Report a change on stdout (the viewer has no text overlay)."""
        self.log.append(text)
        print(f"view: {text}", flush=True)

    def place_camera(self) -> None:
        """Put the camera on its orbit around the target, looking at it."""
        from sinewy.render.camera import look_rotation

        offset = np.array([math.cos(self.pitch) * math.sin(self.yaw), math.sin(self.pitch),
                           math.cos(self.pitch) * math.cos(self.yaw)]) * self.distance
        eye = self.target + offset
        self.camera.position = eye
        self.camera.rotation = look_rotation(eye, self.target)


def build_viewer(options: argparse.Namespace) -> Any:
    """The viewer's App for parsed ``sinewy view`` options (not yet run)."""
    from sinewy.core.app import App, Order, Stage
    from sinewy.core.assets import load_asset
    from sinewy.core.watch import Watcher, poll_watched, watch_file
    from sinewy.render import (
        Camera3D,
        GameObject,
        Model,
        PbrMaterial,
        Recorder,
        RenderPlugin,
        SunLight,
        spawn_light,
    )
    from sinewy.render.transform import Transform

    from .overlay import BoneOverlay
    from .plugin import AnimPlugin
    from .spawn import spawn_asset

    width, _, height = options.size.partition("x")
    if not (width.isdigit() and height.isdigit()):
        raise ValueError(f"--size {options.size!r}: expected WIDTHxHEIGHT, like 640x480")
    path = snw_for(options.file)
    asset = load_asset(path)
    if not asset.meshes:
        raise AnimError(f"{path}: the file has no meshes to show")
    start = find_clip(asset, options.clip, source=str(path)) if asset.clips else None
    headless = bool(options.headless or options.record)
    plugins: list[Any] = [RenderPlugin(int(width), int(height), headless=headless,
                                       title=f"sinewy view {options.file.name}", msaa=4),
                          AnimPlugin(skinning=options.skinning)]
    try:
        from sinewy.input.plugin import InputPlugin
    except ImportError:
        pass
    else:
        plugins.append(InputPlugin(script=options.input_script))
    app = App(plugins, headless=headless, fixed_dt=1 / 30)
    app.insert_resource(Watcher())
    app.add_system(poll_watched, Stage.INPUT, order=Order.FIRST)
    if path != options.file:  # a source: converted again when it changes (the .snw follows)
        watch_file(app, options.file, snw_for, what="source")
    if options.record:
        app.insert_resource(Recorder(options.record, fps=30))
    low, high = _bounds(asset)
    size = high - low
    columns = math.ceil(math.sqrt(options.crowd))
    spacing = 1.3 * max(size[0], size[2], 1e-3)
    instances = []
    for k in range(options.crowd):
        row, column = divmod(k, columns)
        position = ((column - (columns - 1) / 2) * spacing, 0.0, -row * spacing)
        duration = 0.0 if start is None else start.duration
        instances.append(spawn_asset(app, path, position=position, clip=start,
                                     time=duration * k / options.crowd, speed=options.speed))
    rows = math.ceil(options.crowd / columns)
    extent = np.array([spacing * (columns - 1) + size[0], size[1],
                       spacing * (rows - 1) + size[2]])
    target = np.array([0.0, (low[1] + high[1]) / 2, -spacing * (rows - 1) / 2])
    floor = 30 * float(np.linalg.norm(extent))
    GameObject(app, Model.plane(floor), PbrMaterial((0.18, 0.19, 0.16), roughness=0.9),
               position=(0.0, float(low[1]), target[2]))
    spawn_light(app, SunLight(3.0), target=(-0.4, -1.0, -0.6))
    camera = Transform()
    app.spawn(Camera3D(clear_color=(0.16, 0.18, 0.24, 1.0), near=floor * 1e-4, far=floor),
              camera)
    overlay = BoneOverlay(instances[:16])
    overlay.enabled = options.bones
    animated = [i for i in instances if i.animator is not None]
    entries = _entries(asset)
    viewer = Viewer(animated, entries, 0 if start is None else asset.clips.index(start),
                    options.crossfade, options.cycle, target,
                    1.05 * float(np.linalg.norm(extent)) + 1e-3,  # its bounding sphere fits
                    overlay, camera)
    if start is None:
        viewer.current = len(entries) - 1
    viewer.set_speed(options.speed)
    app.insert_resource(viewer)
    viewer.say(f"{path.name}: {len(instances)} instance(s); clips: "
               + ", ".join(f"{n + 1} {label}" for n, (label, _) in enumerate(entries)))
    if (options.blend or options.graph) and animated:
        from .viewgraph import install

        install(app, viewer, asset, options.graph, (int(width), int(height)))
    watch_file(app, instances[0].loaded.path, lambda _path: viewer.reloaded(), what="view")
    app.add_system(_start, Stage.STARTUP)
    app.add_system(_control, Stage.UPDATE)
    return app


def _entries(asset: Any) -> list[tuple[str, Any]]:
    """The viewer's clip list: each clip of ``asset``, then the rest pose."""
    return [*((f"{clip.name} ({clip.duration:.2f} s)", clip) for clip in asset.clips),
            ("rest pose", None)]


def _bounds(asset: Any) -> tuple[np.ndarray, np.ndarray]:
    """The box holding the meshes at rest and at five times of every clip."""
    poses = [Animator(asset.nodes)]
    poses += [Animator.for_asset(asset, clip, time=clip.duration * k / 4, loop=False)
              for clip in asset.clips for k in range(5)]
    points = np.concatenate([p for a in poses for p in mesh_positions(asset, a.world)])
    return points.min(axis=0), points.max(axis=0)


def _start(app: Any) -> None:
    """STARTUP: the key bindings (with sinewy-input), the bone pass, the first camera place."""
    from sinewy.render import RenderSettings
    from sinewy.render.system import Renderer

    viewer = app.resource(Viewer)
    app.resource(Renderer).drawers.append(viewer.overlay)
    app.resource(RenderSettings).shadow_distance = 3.0 * viewer.distance  # the whole crowd
    actions = _actions(app)
    if actions is not None:
        for action, controls in KEYS.items():
            actions.bind(action, *controls)
    viewer.place_camera()


def _actions(app: Any) -> Any:
    try:
        from sinewy.input.actions import Actions
    except ImportError:
        return None
    return app.resource(Actions) if app.has_resource(Actions) else None


def _control(app: Any) -> None:
    """UPDATE: keys switch clips, change the speed, toggle the bones, orbit; ``--cycle``."""
    viewer = app.resource(Viewer)
    dt = app.time.fixed_dt
    actions = _actions(app)
    if actions is not None:
        pressed = actions.step_pressed
        for n in range(1, min(9, len(viewer.entries)) + 1):
            if pressed(f"clip_{n}"):
                viewer.switch(n - 1)
        if pressed("next"):
            viewer.switch(viewer.current + 1)
        if pressed("previous"):
            viewer.switch(viewer.current - 1)
        if pressed("faster") or pressed("slower"):
            viewer.set_speed(viewer.speed * (1.25 if pressed("faster") else 0.8))
            viewer.say(f"speed {viewer.speed:.2f}")
        if pressed("pause"):
            viewer.paused = not viewer.paused
            viewer.set_speed(viewer.speed)
            viewer.say("paused" if viewer.paused else "playing")
        if pressed("bones"):
            viewer.overlay.enabled = not viewer.overlay.enabled
            viewer.say(f"bones {'on' if viewer.overlay.enabled else 'off'}")
        viewer.yaw += 1.5 * dt * actions.axis("orbit_left", "orbit_right")
        viewer.pitch = float(np.clip(viewer.pitch + dt * actions.axis("orbit_down", "orbit_up"),
                                     -1.2, 1.4))
        viewer.distance *= 1.0 + dt * actions.axis("zoom_in", "zoom_out")
    viewer.since_switch += dt
    if viewer.cycle > 0 and viewer.since_switch >= viewer.cycle:
        viewer.switch(viewer.current + 1)
    viewer.place_camera()
