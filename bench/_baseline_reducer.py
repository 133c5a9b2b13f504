"""The key reduction of before the vectorised reducer, for the benchmarks' baselines.

``load()`` returns the reducer of commit ``BASELINE_COMMIT`` (``packages/fbx/src/sinewy/fbx/
reduce.py``: one candidate key removal at a time, about 21k subtree evaluations on a 20 s
Mixamo clip) with the version-2 clip model and 16-bit quantisation it builds on, read from this
repository's git history and run as it was. Its clips are only measured (the current format
cannot hold them); its ``reduce_clip``, ``clip_bytes`` and ``model_space_error`` are those of
that commit.
"""

from __future__ import annotations

import subprocess
import sys
import types
from functools import cache

from _common import ROOT

BASELINE_COMMIT = "a95e956"
_SOURCES = {
    "quantise": "packages/core/src/sinewy/core/assets/quantise.py",
    "model": "packages/core/src/sinewy/core/assets/model.py",
    "reduce": "packages/fbx/src/sinewy/fbx/reduce.py",
}


def _source(path: str) -> str:
    try:
        return subprocess.run(["git", "show", f"{BASELINE_COMMIT}:{path}"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError) as error:
        raise SystemExit(f"baseline reducer: cannot read {path} at {BASELINE_COMMIT} from git "
                         f"({error}); the benchmark needs the repository's history") from None


def _module(name: str, code: str) -> types.ModuleType:
    module = types.ModuleType(name)
    sys.modules[name] = module
    exec(compile(code, f"{BASELINE_COMMIT}:{name}", "exec"), module.__dict__)
    return module


@cache
def load() -> types.ModuleType:
    """The baseline ``reduce`` module (imported once)."""
    assets = _module("_baseline_assets", _source(_SOURCES["quantise"]))
    model = _source(_SOURCES["model"]).replace("from .quantise import", "from _baseline_assets "
                                               "import")
    exec(compile(model, f"{BASELINE_COMMIT}:model", "exec"), assets.__dict__)
    reduce = _source(_SOURCES["reduce"]).replace("from sinewy.core.assets import (",
                                                 "from _baseline_assets import (")
    reduce = reduce.replace("from sinewy.fbx.scene import", "from sinewy.offline.scene import")
    return _module("_baseline_reduce", reduce)
