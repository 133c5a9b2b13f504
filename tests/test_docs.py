"""The docs site builds with no warning, and every tutorial and how-to runs as a reader follows it.

A page's code blocks run in order in a fresh folder: a ```` ```python title="NAME" ```` block
writes the file NAME (a later block with the same title replaces it, as the reader's editor
does), an untitled ```` ```python ```` block runs with the venv's python, and each line of a
```` ```sh ```` block runs with the venv's commands first on PATH; it must exit 0. Blocks in other
languages (``text``, ``toml`` with a title is written like python) are shown only. HTML comments
give the test what the reader brings: ``<!-- test: copy SHARED/PATH NAME -->`` copies a shared
file in (the page skips, saying so, where ../shared is absent), and ``<!-- test: picture MADE
SHOWN -->`` checks that the picture the page shows (SHOWN, under docs/) is the one its commands
just made (MADE), within llvmpipe's tolerance: the pictures are made by the tutorial's own code.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from project_paths import SHARED

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted([*DOCS.glob("tutorials/*.md"), *DOCS.glob("howto/*.md")])
BLOCK = re.compile(r"^```(\w+)([^\n]*)\n(.*?)^```\s*$|<!-- test: (.*?) -->", re.S | re.M)
TITLE = re.compile(r'title="([^"]+)"')
BIN = Path(sys.executable).parent
PICTURE_TOLERANCE = 3  # mean absolute difference per channel, 0-255 (llvmpipe rounding)


def steps(page: Path) -> list[tuple[str, str, str]]:
    """(kind, argument, text) of every block and directive of ``page``, in order."""
    found = []
    for match in BLOCK.finditer(page.read_text()):
        language, info, text, directive = match.groups()
        if directive is not None:
            verb, _, rest = directive.strip().partition(" ")
            found.append((verb, rest, ""))
        elif (title := TITLE.search(info)) is not None:
            found.append(("file", title.group(1), text))
        elif language in ("python", "sh"):
            found.append((language, "", text))
    return found


def run(args: list[str], folder: Path, env: dict[str, str], what: str) -> None:
    done = subprocess.run(args, cwd=folder, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, (f"{what} exited {done.returncode}\n{done.stdout[-3000:]}\n"
                                  f"{done.stderr[-3000:]}")


def picture_difference(made: Path, shown: Path) -> float:
    with Image.open(made) as a, Image.open(shown) as b:
        first, second = (np.asarray(i.convert("RGB"), np.int16) for i in (a, b))
    assert first.shape == second.shape, f"{made.name} is {first.shape}, {shown} {second.shape}"
    return float(np.abs(first - second).mean())


def follow(page: Path, folder: Path) -> None:
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
           "INVADERS_HISCORE": str(folder / "hiscore.json"), "HOME": str(folder / "home"),
           "XDG_CONFIG_HOME": str(folder / "config"), "XDG_CACHE_HOME": str(folder / "cache"),
           "XDG_DATA_HOME": str(folder / "data")}
    for kind, argument, text in steps(page):
        if kind == "file":
            (folder / argument).parent.mkdir(parents=True, exist_ok=True)
            (folder / argument).write_text(text)
        elif kind == "python":
            run([sys.executable, "-c", text], folder, env, f"{page.name}: a python block")
        elif kind == "sh":
            for line in filter(None, (ln.strip() for ln in text.splitlines())):
                if not line.startswith("#"):
                    run(["bash", "-c", line], folder, env, f"{page.name}: `{line}`")
        elif kind == "copy":
            source, name = argument.split()
            path = SHARED / source
            if not path.exists():
                pytest.skip(f"{page.name} uses {path}, absent (../shared beside the project)")
            shutil.copy(path, folder / name)
        elif kind == "picture":
            made, shown = argument.split()
            difference = picture_difference(folder / made, DOCS / shown)
            assert difference <= PICTURE_TOLERANCE, (
                f"{page.name}: docs/{shown} is not what the page's commands make now "
                f"(mean difference {difference:.2f}); copy {made} over it")
        else:
            raise AssertionError(f"{page.name}: unknown test directive {kind!r}")


@pytest.mark.gl
@pytest.mark.parametrize("page", PAGES, ids=[p.relative_to(DOCS).as_posix() for p in PAGES])
def test_page_runs_as_written(page: Path, tmp_path: Path, headless) -> None:
    assert steps(page), f"{page}: no code to run"
    follow(page, tmp_path)


def test_every_page_is_in_the_site(tmp_path: Path) -> None:
    nav = (ROOT / "mkdocs.yml").read_text()
    for page in DOCS.rglob("*.md"):
        assert page.relative_to(DOCS).as_posix() in nav, f"{page} is in no nav section"


def test_site_builds_with_no_warning(tmp_path: Path) -> None:
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([str(BIN / "mkdocs"), "build", "--strict", "-q", "-f",
                           str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and "WARNING" not in done.stderr, done.stderr[-4000:]
    assert (tmp_path / "site" / "index.html").is_file()


def test_a_page_that_fails_is_caught(tmp_path: Path) -> None:
    """The collector itself: a written file a later line runs, and a failing line fails."""
    page = tmp_path / "page.md"
    page.write_text('```python title="mod.py"\nVALUE = 3\n```\n\n```sh\n'
                    'python -c "import mod; assert mod.VALUE == 3"\n```\n'
                    '```sh\npython -c "raise SystemExit(2)"\n```\n')
    folder = tmp_path / "run"
    folder.mkdir()
    with pytest.raises(AssertionError, match="exited 2"):
        follow(page, folder)
