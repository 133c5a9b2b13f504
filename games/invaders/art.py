"""The game's pixel art, drawn for sinewy as bit rows (``#`` ink, ``.`` none), and the sprite
sheet and shield images made from it. White ink: sprites are tinted by their ``color``.

Every sprite is one 16 x 8 cell of one sheet (one texture, so one instanced draw), its ink
centred in the cell; ``ink_box(frame)`` gives where the ink is, for the game's hit tests.
"""

from __future__ import annotations

import numpy as np

CELL = (16, 8)  # width, height of every frame, in pixels (world units)
COLUMNS = 8

ART: dict[str, tuple[str, ...]] = {
    # three kinds of alien, two frames each: a jelly (30 points), a bat (20), a mushroom (10)
    "jelly0": ("....####....",
               "..########..",
               ".##########.",
               ".###.##.###.",
               ".##########.",
               "...#.##.#...",
               "..#..##..#..",
               ".#...##...#."),
    "jelly1": ("....####....",
               "..########..",
               ".##########.",
               ".###.##.###.",
               ".##########.",
               "...#.##.#...",
               "...#.##.#...",
               "....#..#...."),
    "bat0": ("#....##....#",
             "##..####..##",
             "###.#..#.###",
             ".##########.",
             "..########..",
             "...#.##.#...",
             "..#......#..",
             "............"),
    "bat1": (".....##.....",
             "....####....",
             "....#..#....",
             ".##########.",
             "############",
             "#..#.##.#..#",
             "#.#......#.#",
             "............"),
    "mushroom0": ("...######...",
                  ".##.####.##.",
                  "############",
                  "##..####..##",
                  "...######...",
                  "...#.##.#...",
                  "..##....##..",
                  ".#........#."),
    "mushroom1": ("...######...",
                  ".####..####.",
                  "############",
                  "##..####..##",
                  "...######...",
                  "...#.##.#...",
                  "...##..##...",
                  "..##....##.."),
    "pop": ("#...#..#...#",
            ".#..#..#..#.",
            "..#......#..",
            "##...##...##",
            "..#......#..",
            ".#..#..#..#.",
            "#...#..#...#",
            "............"),
    "cannon": ("......#......",
               ".....###.....",
               ".....#.#.....",
               "..#########..",
               ".###########.",
               "#############",
               "#.#.#.#.#.#.#",
               ".#.#.#.#.#.#."),
    "wreck0": (".....#.#.....",
               "..#.......#..",
               "....#.#.#....",
               ".#..#####..#.",
               "...#######...",
               "#.#########.#",
               ".#.#.#.#.#.#.",
               "#.#.#.#.#.#.#"),
    "wreck1": ("#.....#.....#",
               "...#.....#...",
               ".#...#.#...#.",
               "....##.##....",
               "..#.#####.#..",
               ".####.#.####.",
               "#.#.#.#.#.#.#",
               ".#.#.#.#.#.#."),
    "saucer": ("......####......",
               ".....#....#.....",
               "...##########...",
               ".##############.",
               "#.#.#.#.#.#.#.#.",
               ".##############.",
               "...##......##...",
               "..#..........#.."),
    "saucer_pop": ("#.....#..#.....#",
                   "..#..#....#..#..",
                   ".....##..##.....",
                   "##..#.####.#..##",
                   ".....##..##.....",
                   "..#..#....#..#..",
                   "#.....#..#.....#",
                   "................"),
    "shot": ("#",
             "#",
             "#",
             "#"),
    "burst": ("#..#..#.",
              ".#.##.#.",
              "..####..",
              "########",
              "..####..",
              ".#.##.#.",
              "#..#..#.",
              "........"),
    "zigzag0": (".#.",
                "#..",
                ".#.",
                "..#",
                ".#.",
                "#..",
                ".#."),
    "zigzag1": (".#.",
                "..#",
                ".#.",
                "#..",
                ".#.",
                "..#",
                ".#."),
    "spike0": (".#.",
               ".#.",
               ".#.",
               ".#.",
               "###",
               ".#.",
               ".#."),
    "spike1": (".#.",
               "###",
               ".#.",
               ".#.",
               ".#.",
               ".#.",
               "###"),
    "splat": ("#.#..#",
              ".####.",
              "######",
              ".####.",
              "#.##.#",
              ".#..#."),
    "solid": ("#" * 16,) * 8,
}
FRAMES = {name: index for index, name in enumerate(ART)}
ALIEN_KINDS = ("jelly", "bat", "mushroom")  # top row first


def bits(rows: tuple[str, ...], name: str = "art") -> np.ndarray:
    """Bit rows as a bool array, top row first; rows of unequal length or other characters
    than ``#`` and ``.`` are refused."""
    if len({len(row) for row in rows}) != 1 or any(set(row) - {"#", "."} for row in rows):
        raise ValueError(f"{name}: bit rows must be of one length and only '#' and '.'")
    return np.array([[char == "#" for char in row] for row in rows], bool)


def _placed(name: str) -> tuple[np.ndarray, int, int]:
    ink = bits(ART[name], name)
    height, width = ink.shape
    if width > CELL[0] or height > CELL[1]:
        raise ValueError(f"{name}: {width}x{height} pixels do not fit a {CELL} cell")
    return ink, (CELL[0] - width) // 2, (CELL[1] - height) // 2


def ink_box(name: str) -> tuple[float, float, float, float]:
    """Where a frame's ink is, from the sprite's centre: (left, bottom, width, height)."""
    ink, left, top = _placed(name)
    height, width = ink.shape
    return (left - CELL[0] / 2, CELL[1] / 2 - top - height, float(width), float(height))


def sheet_pixels() -> np.ndarray:
    """Every frame of ``ART`` in a grid of ``COLUMNS`` cells a row: (H, W, 4) uint8 RGBA,
    white ink on transparent, frame 0 at the top left."""
    rows = -(-len(ART) // COLUMNS)
    pixels = np.zeros((rows * CELL[1], COLUMNS * CELL[0], 4), np.uint8)
    for index, name in enumerate(ART):
        ink, left, top = _placed(name)
        y = index // COLUMNS * CELL[1] + top
        x = index % COLUMNS * CELL[0] + left
        pixels[y:y + ink.shape[0], x:x + ink.shape[1]][ink] = 255
    return pixels


SHIELD_SIZE = (22, 16)  # width, height


def shield_bits() -> np.ndarray:
    """A shield as a bool grid (top row first): a dome on a block with an arched gate, made
    from circles so that it erodes pixel by pixel."""
    width, height = SHIELD_SIZE
    y, x = np.mgrid[0:height, 0:width] + 0.5
    centre = width / 2
    dome = (x - centre) ** 2 / (centre**2) + (y - 7) ** 2 / 49 <= 1
    body = y >= 7
    gate = (x - centre) ** 2 + (y - height) ** 2 <= 5.5**2
    return (dome | body) & ~gate


def shield_pixels(grid: np.ndarray) -> np.ndarray:
    """A shield grid as white-on-transparent RGBA pixels for its texture."""
    pixels = np.zeros((*grid.shape, 4), np.uint8)
    pixels[grid] = 255
    return pixels
