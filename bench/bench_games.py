"""Benchmarks of the games: ``games.gears.frame``, headless frames of sinewy gears per
CPU-second at 640x480 with 10 enemies (the computer player playing), against the same scene
with no enemies, built and measured in the same process.

    .venv/bin/python bench/bench_games.py [--enemies N] [--profile]

``--profile`` also prints where a frame's wall time goes, by stage and system (the App's
``FrameProfile``, as ``sinewy run --profile`` prints it).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from _common import ROOT, best_time, record

GAME = ROOT / "games" / "gears"
sys.path.insert(0, str(GAME.parent))
WARM = 70  # frames before timing: the title is left at frame 46, the level is in play
ROUNDS, FRAMES = 5, 20


def make_app(enemies: int, size: tuple[int, int] = (640, 480)):
    """A started App of sinewy gears as ``sinewy run games/gears --headless`` builds it."""
    from gears import game
    from sinewy.core.app import App
    from sinewy.core.plugin import DefaultPlugins
    from sinewy.render import RenderSettings

    os.environ["GEARS_ENEMIES"] = str(enemies)
    app = App([DefaultPlugins()], headless=True, game_dir=GAME)
    with app.use_world():
        game.setup(app)
    app.insert_resource(RenderSettings(*size, fog_density=0.008, shadow_distance=24.0,
                                       shadow_cascades=1))
    app.startup()
    for _ in range(WARM):
        app.update()
    return app


def frames_per_cpu_second(enemies: int, profile: bool = False):
    app = make_app(enemies)
    if profile:
        from sinewy.core.profile import FrameProfile

        app.profile = FrameProfile()
    timing = best_time(app.update, repeat=ROUNDS, number=FRAMES)
    if profile:
        print(f"--- {enemies} enemies ---")
        print(app.profile.table())
    app.shutdown()
    return 1 / timing


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--enemies", type=int, default=10)
    parser.add_argument("--profile", action="store_true")
    options = parser.parse_args()
    baseline = frames_per_cpu_second(0, options.profile)
    value = frames_per_cpu_second(options.enemies, options.profile)
    record("games.gears.frame", value, "fps", "the same scene with no enemies", baseline,
           {"enemies": options.enemies, "size": "640x480", "frames": ROUNDS * FRAMES,
            "player": "the computer player", "machine": "llvmpipe, 2 shared cores"})


if __name__ == "__main__":
    os.chdir(Path(__file__).resolve().parents[1])
    main()
