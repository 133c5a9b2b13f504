"""convert_batch on a Dask distributed cluster (a LocalCluster on 127.0.0.1 started here) and
in local worker processes: replies are checked before anything is written."""

from __future__ import annotations

import re
import shutil
from collections.abc import Iterator
from pathlib import Path

import misbehaving
import pytest
import sinewy.offline.batch as batch
from sinewy.fbx.cli import main
from sinewy.fbx.convert import CONVERTER_VERSION, convert_file
from sinewy.offline.batch import Job, convert_batch, run_remote_job

distributed = pytest.importorskip("distributed")


def test_batch_on_a_local_cluster(fbx_dir: Path, tmp_path: Path,
                                  capsys: pytest.CaptureFixture) -> None:
    library = tmp_path / "library"
    library.mkdir()
    for name in ("ufbx/maya_cube_7100_binary.fbx", "ufbx/max2009_cube_anim_5800_binary.fbx"):
        shutil.copy(fbx_dir / name, library)
    (library / "broken.fbx").write_bytes(b"nope")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        results = convert_batch([library], tmp_path / "dask", scheduler=cluster.scheduler_address)
        assert [Path(r["source"]).name for r in results] == [
            "broken.fbx", "max2009_cube_anim_5800_binary.fbx", "maya_cube_7100_binary.fbx"]
        assert ["error" in r for r in results] == [True, False, False]
        # The command line takes the same path; everything is cached now.
        code = main(["convert", str(library), "-o", str(tmp_path / "dask"), "--scheduler",
                     cluster.scheduler_address])
        assert code == 1  # broken.fbx still fails
        assert "2 unchanged, 1 failed" in capsys.readouterr().err
    local = convert_batch([library], tmp_path / "local")
    for result in local:
        if "error" not in result:
            twin = tmp_path / "dask" / Path(result["output"]).name
            assert twin.read_bytes() == Path(result["output"]).read_bytes()
        assert "sinewy-fbx-" not in results[0]["error"]  # named by its own path, not scratch


def test_workers_need_no_shared_files(fbx_dir: Path, tmp_path: Path) -> None:
    """A worker converts the bytes it is sent: the job's paths exist only on the client."""
    source = fbx_dir / "ufbx/max2009_cube_anim_5800_binary.fbx"
    job = Job("/studio/library/cube.fbx", "/studio/out/cube.snw")
    report, output = run_remote_job(job, source.read_bytes(), {})
    assert report["source"] == job.src and report["output"] == job.dst
    local = tmp_path / "cube.snw"
    shutil.copy(source, tmp_path / "cube.fbx")
    convert_file(tmp_path / "cube.fbx", local)
    assert output == local.read_bytes()
    report, output = run_remote_job(job, b"not an fbx", {})
    assert output == b"" and report["error"].startswith("/studio/library/cube.fbx: ")


def test_a_task_lost_on_the_cluster_is_that_file_error(fbx_dir: Path, tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """A task that raises on the cluster (a lost worker, say) fails its own file, one line."""
    import sinewy.offline.batch as convert

    def lost(job: Job, data: bytes, options: dict) -> tuple[dict, bytes]:
        raise RuntimeError("worker lost")

    monkeypatch.setattr(convert, "run_remote_job", lost)
    source = fbx_dir / "ufbx/maya_cube_7100_binary.fbx"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        results = convert_batch([source], tmp_path / "out", scheduler=cluster.scheduler_address)
    assert results == [{"source": str(source), "output": str(tmp_path / "out" /
                                                               "maya_cube_7100_binary.snw"),
                        "error": f"{source}: cluster task failed: RuntimeError: worker lost"}]


def test_a_worker_with_another_converter_is_refused(fbx_dir: Path, tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """A worker running other converter code writes another cache key (so the client would
    convert again forever) and other bytes: its output is refused, naming both versions."""
    import sinewy.offline.batch as convert

    real = convert.run_remote_job

    def elsewhere(job: Job, data: bytes, options: dict) -> tuple[dict, bytes]:
        report, output = real(job, data, options)
        return {**report, "converter_version": "sinewy-fbx 0.0.9 (older)"}, output

    monkeypatch.setattr(convert, "run_remote_job", elsewhere)
    source = fbx_dir / "ufbx/maya_cube_7100_binary.fbx"
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        [result] = convert_batch([source], out, scheduler=cluster.scheduler_address)
    assert result["error"] == (f"{source}: the cluster worker runs another converter "
                               f"(sinewy-fbx 0.0.9 (older)) than this client "
                               f"({CONVERTER_VERSION}): install the same one on both")
    assert not out.exists()


@pytest.fixture(scope="module")
def cluster() -> Iterator[object]:
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as local:
        yield local


@pytest.fixture()
def two_files(fbx_dir: Path, tmp_path: Path) -> Path:
    library = tmp_path / "library"
    library.mkdir()
    shutil.copy(fbx_dir / "ufbx/maya_cube_7100_binary.fbx", library / "cube.fbx")
    shutil.copy(fbx_dir / "assimp/box.fbx", library / "box.fbx")
    return library


MISBEHAVING = {  # the worker's reply -> what the client says, for each file
    "garbage": r"sent 19 bytes that are not this file's output \(reply: file is 19 bytes, "
               r"shorter than the 48-byte header\); nothing written",
    "flipped_byte": r"sent \d+ bytes that are not this file's output \(reply: (section .*: "
                    r"checksum mismatch \(payload corrupt\)|padding at offsets \d+\.\.\d+ is "
                    r"not zero \(file corrupt\))\); nothing written$",
    "edited": r"not this file's output \(metadata 'content_digest' is '",
    "another_asset": r"not this file's output \(metadata 'content_digest' is '",
    "empty": r"sent no output and no error$",
    "not_a_pair": r"sent 'done!', expected a \(report, bytes\) pair; nothing written$",
    "long_error": r": x{400,}\.\.\. \(the .*'s error, cut\)$",
}


@pytest.mark.parametrize("how", ["cluster", "local"])
@pytest.mark.parametrize("reply", list(MISBEHAVING))
def test_a_bad_reply_is_that_file_error_and_writes_nothing(
        two_files: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        request: pytest.FixtureRequest, reply: str, how: str) -> None:
    monkeypatch.setattr(batch, "run_remote_job", getattr(misbehaving, reply))
    where = {"scheduler": request.getfixturevalue("cluster").scheduler_address} \
        if how == "cluster" else {"jobs": 2}
    out = tmp_path / "out"
    results = convert_batch([two_files], out, **where)
    for result in results:
        assert result["error"].startswith(f"{result['source']}: "), result["error"]
        assert re.search(MISBEHAVING[reply], result["error"]), result["error"]
        assert len(result["error"]) < 1000
    assert not out.exists() or list(out.iterdir()) == []


@pytest.mark.parametrize("how", ["cluster", "local"])
def test_a_hung_task_times_out_naming_its_file(two_files: Path, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch,
                                               request: pytest.FixtureRequest, how: str) -> None:
    monkeypatch.setattr(batch, "run_remote_job", misbehaving.hangs)
    where = {"scheduler": request.getfixturevalue("cluster").scheduler_address} \
        if how == "cluster" else {"jobs": 2}
    misbehaving.RELEASE.clear()
    try:
        results = convert_batch([two_files], tmp_path / "out", timeout=3, **where)
    finally:
        misbehaving.RELEASE.set()  # frees the cluster's worker threads
    what = "cluster task timed out after 3 s (cancelled)" if how == "cluster" else \
        "worker process timed out after 3 s"
    assert [r["error"] for r in results] == [f"{r['source']}: {what}" for r in results]
    assert not (tmp_path / "out").exists()


def test_a_good_reply_is_written_and_cached(two_files: Path, tmp_path: Path, cluster: object
                                            ) -> None:
    """The checks pass the real thing: the outputs equal a local conversion's, and a second
    run keeps them."""
    out = tmp_path / "out"
    first = convert_batch([two_files], out, scheduler=cluster.scheduler_address)
    assert [r["cached"] for r in first] == [False, False]
    assert [r["cached"] for r in convert_batch([two_files], out, jobs=2)] == [True, True]
    for name in ("box", "cube"):
        local = tmp_path / f"{name}.snw"
        convert_file(two_files / f"{name}.fbx", local)
        assert (out / f"{name}.snw").read_bytes() == local.read_bytes()
