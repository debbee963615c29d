"""Progress lines on stderr for long batch runs (batch/progress.py, issue 18): none on a short
run, a line per stage step once a run is long, never one on a refused run (its one line only)."""
import io
import json
import os

import pytest

from offset_inspector.batch import progress
from offset_inspector.core.formats import exchange

from .test_fuzz_batch import PREFIX, run_main, sheet

PROGRESS = PREFIX + "progress: "
PAIR_SKIPPED = PREFIX + "pair: skipped: "  # the two sheets lie on each other: no G1 pair


def without_the_pair_note(err):
    """stderr's lines but the one saying the pair method was skipped (after the result)."""
    lines = err.splitlines()
    assert [line for line in lines if line.startswith(PAIR_SKIPPED)] == lines[-1:]
    return lines[:-1]


@pytest.fixture
def source(tmp_path):
    path = tmp_path / "in.json"
    exchange.write(path, [sheet("a"), sheet("b", weights=None)])
    return path


@pytest.fixture
def at_once(monkeypatch):
    """Progress from the first step on, every step (as a long run reports)."""
    monkeypatch.delenv("OFFSET_INSPECTOR_PROGRESS_AFTER", raising=False)
    monkeypatch.setattr(progress, "AFTER", 0.0)
    monkeypatch.setattr(progress, "EVERY", 0.0)


def test_a_run_shorter_than_the_wait_prints_no_progress(source, tmp_path, monkeypatch):
    monkeypatch.setattr(progress, "AFTER", 3600.0)
    monkeypatch.setattr(progress, "EVERY", 0.0)
    code, out, err = run_main("diagnose", source, "--distance", "0.1", "--out", tmp_path / "d")
    assert code == 0 and without_the_pair_note(err) == []
    assert "inspection meshes and report.json written" in out


@pytest.mark.parametrize("value, after", [("off", float("inf")), ("never", float("inf")),
                                          ("12.5", 12.5), ("0", 0.0), ("x", None), ("-1", None)])
def test_the_wait_can_be_set_in_the_environment(monkeypatch, value, after):
    monkeypatch.setenv("OFFSET_INSPECTOR_PROGRESS_AFTER", value)
    assert progress.Progress().after == (progress.AFTER if after is None else after)


def test_a_long_run_reports_every_stage_on_stderr_and_writes_the_same(source, tmp_path, at_once):
    code, out, err = run_main("diagnose", source, "--distance", "0.1", "--out", tmp_path / "d")
    assert code == 0
    lines = without_the_pair_note(err)
    assert lines and all(line.startswith(PROGRESS) for line in lines)
    text = "\n".join(lines)
    for stage in ("offset elber", "offset independent", "diagnostics of the base surfaces 2/2",
                  "diagnostics of the elber offsets", "writing the meshes 0/6"):
        assert stage in text
    assert "(100 %)" in text
    assert "progress" not in out  # stdout: the result lines only
    report = json.loads((tmp_path / "d" / "report.json").read_text())
    assert len(report["objects"]) == 6
    assert sorted(os.listdir(tmp_path / "d")) == sorted(
        [o["mesh"] for o in report["objects"]] + ["report.json"])


@pytest.mark.parametrize("case", ["absurd distance", "missing input", "out is a file",
                                  "out under a file", "no surface"])
def test_a_refused_run_prints_its_one_line_and_no_progress(case, source, tmp_path, at_once):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    empty = tmp_path / "empty.json"
    exchange.write(empty, [])
    argv = {"absurd distance": [source, "--distance", "1e9", "--out", tmp_path / "d"],
            "missing input": [tmp_path / "nope.json", "--distance", "0.1", "--out", tmp_path / "d"],
            "out is a file": [source, "--distance", "0.1", "--out", blocker],
            "out under a file": [source, "--distance", "0.1", "--out", blocker / "d"],
            "no surface": [empty, "--distance", "0.1", "--out", tmp_path / "d"]}[case]
    code, out, err = run_main("diagnose", *argv)
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith(PREFIX)
    assert "progress" not in err
    assert not (tmp_path / "d").exists()
    if case.startswith("out"):
        assert "cannot create the output folder" in err and blocker.read_text() == "x"


def test_lines_wait_for_the_first_seconds_then_come_at_most_every_few_seconds():
    stream = io.StringIO()
    quiet = progress.Progress(after=3600.0, every=0.0, stream=stream)
    quiet.stage("offset elber", 4)(0.5, "a")
    assert stream.getvalue() == "" and quiet.lines == 0
    sparse = progress.Progress(after=0.0, every=3600.0, stream=stream)
    step = sparse.stage("diagnostics", 10)
    for done in range(11):
        step(done / 10, f"s{done}")
    lines = stream.getvalue().splitlines()
    assert lines == [PROGRESS + "diagnostics 0/10 (0 %): s0, 0 s",
                     PROGRESS + "diagnostics 10/10 (100 %): s10, 0 s"]
