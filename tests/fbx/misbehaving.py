"""Workers that misbehave, standing in for ``sinewy.offline.batch.run_remote_job`` in the batch
tests. A local worker process gets its task function pickled by name, so they live here, in a
module the worker can import (tests/fbx is on its path)."""

from __future__ import annotations

import dataclasses
import os
import signal
import tempfile
import threading
from pathlib import Path
from typing import Any

from fbx_ascii import write_fbx
from sinewy.core.assets import load_asset, write_asset
from sinewy.fbx.convert import CONVERTER_VERSION
from sinewy.offline.batch import Job, run_remote_job

Reply = tuple[dict[str, Any], bytes]
#: Set by a test to let ``hangs`` return (a Dask worker thread cannot be killed).
RELEASE = threading.Event()


def dies_on_cube(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    if job.src.endswith("cube.fbx"):
        os.kill(os.getpid(), signal.SIGKILL)
    return run_remote_job(job, data, options)


def garbage(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    report, _ = run_remote_job(job, data, options)
    return report, b"not an asset at all"


def flipped_byte(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    report, output = run_remote_job(job, data, options)
    at = len(output) - 20  # inside the last section's payload
    return report, output[:at] + bytes([output[at] ^ 0x10]) + output[at + 1:]


def edited(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    """The real output with its vertices moved, rewritten by the format's own writer (every
    crc32 right) and every metadata field kept: the right cache key on other content."""
    report, output = run_remote_job(job, data, options)
    return report, _rewritten(output, lambda asset: dataclasses.replace(asset, meshes=[
        dataclasses.replace(mesh, positions=mesh.positions + 1.0) for mesh in asset.meshes]))


def another_asset(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    """The output of another source with this job's cache key, source hash and options put
    into its metadata (its own content digest is kept: it binds the other key)."""
    report, output = run_remote_job(job, data, options)
    right = load_asset_bytes(output).metadata
    with tempfile.TemporaryDirectory() as folder:
        other = write_fbx(Path(folder) / "other.fbx", corners=[(0, 0, 0), (1, 0, 0), (0, 1, 0)],
                          polygons=[[0, 1, 2]]).read_bytes()
    _, theirs = run_remote_job(Job("other.fbx", "other.snw"), other, options)
    keys = ("cache_key", "source_sha256", "options", "source")
    return report, _rewritten(theirs, lambda asset: dataclasses.replace(
        asset, metadata={**asset.metadata, **{k: right[k] for k in keys}}))


def empty(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    return {"converter_version": CONVERTER_VERSION}, b""


def not_a_pair(job: Job, data: bytes, options: dict[str, Any]) -> Any:
    return "done!"


def long_error(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    return {"converter_version": CONVERTER_VERSION, "error": f"{job.src}: " + "x" * 2_000_000}, b""


def hangs(job: Job, data: bytes, options: dict[str, Any]) -> Reply:
    RELEASE.wait(600)
    return run_remote_job(job, data, options)


def load_asset_bytes(data: bytes) -> Any:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "a.snw"
        path.write_bytes(data)
        asset = load_asset(path)
        return dataclasses.replace(asset, metadata=dict(asset.metadata))


def _rewritten(data: bytes, change: Any) -> bytes:
    asset = change(load_asset_bytes(data))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "b.snw"
        write_asset(path, asset)
        return path.read_bytes()
