"""Marker detection mapped over a ``dask.distributed`` cluster, records gathered into pandas.

::

    from dask.distributed import Client
    import seamark.dask

    client = Client("tcp://scheduler:8786")      # or LocalCluster(), or dask-jobqueue's SLURMCluster
    records = seamark.dask.detect(paths, "4x4_50", method="iterative", inverted=True,
                                  client=client, frames_per_task=900)
    seamark.dask.records_table(records).to_parquet("records.parquet")
    seamark.dask.markers_table(records).to_parquet("markers.parquet")

Work is cut into tasks of ``files_per_task`` still images, and of ``frames_per_task`` frames of
each y4m video (one task per video without it); each task runs :func:`seamark.detect_files` on
a worker (``jobs_per_task`` threads, default 1: Dask's workers are the parallelism). The records
come back in input order (a video's frames in order) and equal ``seamark detect``'s for the same
inputs and options, ``elapsed_ms`` aside. The workers need seamark installed and the files at
the same paths (a shared file system or object-store mount), as for any Dask job.

Ray works the same way: map ``seamark.detect_files`` over the same task list with
``ray.remote`` and concatenate the results in order.

Requires ``dask[distributed]`` and ``pandas`` (``pip install 'seamark[dask]'``; Parquet needs
``pyarrow``).
"""

from __future__ import annotations

import os
from typing import Any, Iterable, List, Optional, Sequence, Tuple

import seamark

__all__ = ["detect", "tasks", "records_table", "markers_table"]

#: One unit of work: (paths, frames) for :func:`seamark.detect_files`.
Task = Tuple[List[str], Optional[Tuple[int, Optional[int]]]]


def _is_video(path: str) -> bool:
    return path.lower().endswith(".y4m")


def _frame_count(path: str) -> int:
    # From the file's size (bare frame headers, as ffmpeg writes): never below the true count,
    # and the last range is open, so every frame lands in exactly one task.
    return seamark.Y4mReader(path).frame_count_estimate()


def tasks(
    inputs: Iterable[Any], files_per_task: int = 8, frames_per_task: Optional[int] = None
) -> List[Task]:
    """The task list :func:`detect` maps: consecutive stills in groups of ``files_per_task``;
    each video whole, or in ranges of ``frames_per_task`` frames (counted here from the file's
    size, without reading it; the last range is open-ended, so no frame is lost if the count is
    off)."""
    if files_per_task < 1:
        raise ValueError(f"files_per_task must be at least 1, got {files_per_task}")
    if frames_per_task is not None and frames_per_task < 1:
        raise ValueError(f"frames_per_task must be at least 1, got {frames_per_task}")
    out: List[Task] = []
    stills: List[str] = []
    for item in inputs:
        path = os.fspath(item)
        if os.path.isdir(path):
            raise ValueError(
                f"{path}: a directory; pass its files (e.g. sorted(pathlib.Path(d).glob('*.png')))"
            )
        if not _is_video(path):
            stills.append(path)
            if len(stills) == files_per_task:
                out.append((stills, None))
                stills = []
            continue
        if stills:
            out.append((stills, None))
            stills = []
        if frames_per_task is None:
            out.append(([path], None))
            continue
        try:
            n = _frame_count(path)
        except (OSError, seamark.SeamarkError):
            out.append(([path], None))  # the worker reports the error record, as the CLI does
            continue
        for a in range(0, n, frames_per_task):
            b = min(a + frames_per_task, n)
            # The last range stays open, so that frames past the count are not lost.
            out.append(([path], (a, None if b == n else b)))
        if n == 0:
            out.append(([path], None))
    if stills:
        out.append((stills, None))
    return out


def _run(task: Task, options: dict) -> List[dict]:
    paths, frames = task
    return seamark.detect_files(paths, frames=frames, **options)


def detect(
    inputs: Iterable[Any],
    dictionary: Any,
    method: str = "none",
    select: str = "first",
    inverted: Optional[bool] = None,
    parameters: Optional[seamark.DetectorParameters] = None,
    client: Any = None,
    files_per_task: int = 8,
    frames_per_task: Optional[int] = None,
    jobs_per_task: int = 1,
) -> List[dict]:
    """Detects markers in images and y4m videos on a Dask cluster; returns the records in
    input order (see the module's documentation).

    ``client``: a ``dask.distributed.Client``; by default the current one
    (``distributed.get_client()``), or, if there is none, Dask's local threaded scheduler.
    """
    import dask
    from dask import delayed

    options = dict(
        dictionary=seamark.dictionary(dictionary),
        method=method,
        select=select,
        inverted=inverted,
        parameters=parameters,
        jobs=jobs_per_task,
    )
    # Checks the options here, with the caller's traceback, rather than on every worker.
    seamark.detect_files([], **options)
    work = tasks(inputs, files_per_task, frames_per_task)
    if client is None:
        try:
            from distributed import get_client

            client = get_client()
        except (ImportError, ValueError):
            client = None
    if client is not None:
        futures = client.map(_run, work, options=options, pure=False)
        parts = client.gather(futures)
    else:
        parts = dask.compute(*[delayed(_run)(t, options) for t in work])
    return [r for part in parts for r in part]


def records_table(records: Sequence[dict]):
    """One row per record (image or frame): ``path``, ``frame``, ``time_s``, ``width``,
    ``height``, ``method``, ``dictionary``, ``threshold``, ``markers`` (count), ``ids`` (list),
    ``error``. Detection percentage per marker is ``ids`` exploded over this table."""
    import pandas as pd

    rows = []
    for r in records:
        ms = r.get("markers") or []
        rows.append(
            dict(
                path=r["path"],
                frame=r.get("frame"),
                time_s=r.get("time_s"),
                width=r.get("width"),
                height=r.get("height"),
                method=r.get("method"),
                dictionary=r.get("dictionary"),
                threshold=r.get("threshold"),
                markers=len(ms),
                ids=[int(m["id"]) for m in ms],
                error=r.get("error"),
            )
        )
    df = pd.DataFrame(
        rows,
        columns=["path", "frame", "time_s", "width", "height", "method", "dictionary",
                 "threshold", "markers", "ids", "error"],
    )
    for col in ("frame", "width", "height", "threshold"):
        df[col] = df[col].astype("Int64")
    df["time_s"] = df["time_s"].astype("float64")
    return df


def markers_table(records: Sequence[dict]):
    """One row per detected marker: ``path``, ``frame``, ``time_s``, ``id`` and the corners
    ``x0, y0, …, x3, y3`` (float32, OpenCV's order)."""
    import numpy as np
    import pandas as pd

    rows = []
    for r in records:
        for m in r.get("markers") or []:
            c = np.asarray(m["corners"], dtype=np.float32).reshape(8)
            rows.append([r["path"], r.get("frame"), r.get("time_s"), int(m["id"]), *c])
    cols = ["path", "frame", "time_s", "id"] + [f"{a}{k}" for k in range(4) for a in "xy"]
    df = pd.DataFrame(rows, columns=cols)
    df["frame"] = df["frame"].astype("Int64")
    df["time_s"] = df["time_s"].astype("float64")
    df["id"] = df["id"].astype("int32")
    for col in cols[4:]:
        df[col] = df[col].astype("float32")
    return df
