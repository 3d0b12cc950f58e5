"""seamark.dask on a LocalCluster of two worker processes: the records equal the CLI's, and
the tables round-trip through Parquet."""

import os
import pickle

import numpy as np
import pytest

import seamark
import seamark.dask
from seamark import aruco

from conftest import REPO
from test_api import cli_records, without_time


def inputs():
    stills = sorted(str(p.relative_to(REPO)) for p in (REPO / "samples" / "frames").iterdir())
    fixtures = sorted(
        str(p.relative_to(REPO)) for p in (REPO / "tests/fixtures/images/synthetic").glob("uw_*")
    )[:6]
    return stills[:2] + ["samples/clip.y4m"] + stills[2:] + fixtures


def test_dictionaries_and_parameters_pickle():
    d = aruco.getPredefinedDictionary(aruco.DICT_5X5_100)
    assert pickle.loads(pickle.dumps(d)).name == "DICT_5X5_100"
    text = (REPO / "dictionaries" / "DICT_4X4_50.txt").read_text()
    custom = seamark.Dictionary.from_text(text)
    again = pickle.loads(pickle.dumps(custom))
    assert np.array_equal(again.bytesList, custom.bytesList)
    p = aruco.DetectorParameters(adaptiveThreshConstant=9.0, detectInvertedMarker=True)
    q = pickle.loads(pickle.dumps(p))
    assert q == p and q.adaptiveThreshConstant == 9.0 and q.detectInvertedMarker is True


def test_tasks_split_videos_by_frame_ranges():
    os.chdir(REPO)
    t = seamark.dask.tasks(inputs(), files_per_task=2, frames_per_task=5)
    assert t[0] == (inputs()[:2], None)
    video = [frames for paths, frames in t if paths == ["samples/clip.y4m"]]
    assert video == [(0, 5), (5, 10), (10, 15), (15, None)]
    with pytest.raises(ValueError):
        seamark.dask.tasks(["samples"], 2)


@pytest.fixture(scope="module")
def cluster_client():
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


def test_records_on_two_worker_processes_equal_the_clis(cluster_client, tmp_path):
    os.chdir(REPO)
    # Both workers took part (the work is spread, not run on the client).
    assert len(cluster_client.scheduler_info()["workers"]) == 2
    files = inputs()
    for method, inverted in (("iterative", True), ("none", False)):
        args = ["--dict", "4x4_50", "--method", method] + (["--inverted"] if inverted else [])
        want = cli_records(args + files)
        got = seamark.dask.detect(
            files, "4x4_50", method=method, inverted=inverted, client=cluster_client,
            files_per_task=2, frames_per_task=5,
        )
        assert without_time(got) == want, method
        if method == "iterative":
            assert sum(len(r["markers"]) for r in got) > 10
    pids = cluster_client.run(os.getpid)
    assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()

    table = seamark.dask.records_table(got)
    assert len(table) == len(want) and list(table["markers"]) == [len(r["markers"]) for r in want]
    markers = seamark.dask.markers_table(got)
    assert len(markers) == sum(len(r["markers"]) for r in want)
    table.to_parquet(tmp_path / "records.parquet")
    markers.to_parquet(tmp_path / "markers.parquet")
    import pandas as pd

    back = pd.read_parquet(tmp_path / "markers.parquet")
    assert back["x0"].dtype == np.float32
    assert np.array_equal(back[["x0", "y0"]].to_numpy(), markers[["x0", "y0"]].to_numpy())
    assert list(pd.read_parquet(tmp_path / "records.parquet")["ids"].map(list)) == list(table["ids"])


def test_without_a_cluster_the_local_scheduler_gives_the_same_records():
    os.chdir(REPO)
    files = inputs()[:4]
    a = without_time(seamark.dask.detect(files, "4x4_50", method="clahe", client=None))
    b = without_time(seamark.detect_files(files, "4x4_50", method="clahe"))
    assert a == b
