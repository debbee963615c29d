"""The workplace's shared data the benchmarks read (bench/run.py puts this folder on the path)."""
import os
import pathlib


def teapot_file():
    """../shared/data/teapot.bpt (or $OFFSET_INSPECTOR_SHARED/data/teapot.bpt), or None."""
    root = pathlib.Path(__file__).resolve().parents[1]
    folders = (os.environ.get("OFFSET_INSPECTOR_SHARED"), root.parent / "shared", "/work/shared")
    for folder in folders:
        if folder and (pathlib.Path(folder) / "data" / "teapot.bpt").exists():
            return pathlib.Path(folder) / "data" / "teapot.bpt"
    return None
