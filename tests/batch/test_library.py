"""diagnose / render of a library (batch/library.py): many models on a local pool of worker
processes, one report.json and index.html; a failed model listed, a killed worker's task retried
once, reruns skipping unchanged models. Small models (a few of the teapot's patches), 2 workers.
"""
import json
import os
import pathlib
import re
import subprocess
import sys

import pytest
from hypothesis import given, strategies as st

from offset_inspector.batch import library
from offset_inspector.core.formats import bpt, exchange

from ..conftest import TEAPOT
from ..support import assert_refused, bpt_text, run_command

HAS_BPY = subprocess.run([sys.executable, "-c", "import importlib.util as u; "
                          "exit(u.find_spec('bpy') is None)"]).returncode == 0
FAST = ("--distance", "0.1", "--methods", "elber")


def write_library(folder, bad=True):
    """a.bpt (two teapot patches), b.bpt (one), c.json (one, as exchange JSON) and, when `bad`,
    bad.bpt (not a .bpt file); notes.txt (no model suffix) besides."""
    patches = bpt.read(TEAPOT)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "a.bpt").write_text(bpt_text(patches[:2]))
    (folder / "b.bpt").write_text(bpt_text(patches[4:5]))
    exchange.write(folder / "c.json", patches[8:9])
    if bad:
        (folder / "bad.bpt").write_text("garbage\n")
    (folder / "notes.txt").write_text("not a model\n")
    return folder


def run(*args, env=None):
    return run_command(*args, env=None if env is None else dict(os.environ, **env), timeout=240)


def library_report(out):
    return json.loads((out / "report.json").read_text(encoding="utf-8"))


def by_file(report):
    return {pathlib.Path(m["file"]).name: m for m in report["models"]}


def assert_nothing_partial(out):
    assert not [p.name for p in out.iterdir() if p.name.startswith(library.PARTIAL)]


def test_a_folder_is_inspected_model_by_model_into_one_report(tmp_path):
    models = write_library(tmp_path / "models")
    out = tmp_path / "out"
    result = run("diagnose", models, *FAST, "--out", out, "--workers", "2")
    assert result.returncode == 1, result.stderr  # one model failed, the rest written
    assert result.stderr.splitlines()[-1].startswith("offset_inspector: ")
    assert "bad.bpt: failed: " in result.stderr
    report = library_report(out)
    records = by_file(report)
    assert sorted(records) == ["a.bpt", "b.bpt", "bad.bpt", "c.json"]  # notes.txt: no model
    assert report["counts"] == {"models": 4, "ok": 3, "failed": 1, "inspected": 4,
                                "unchanged": 0}
    assert records["bad.bpt"]["status"] == "failed"
    assert "expected the patch count" in records["bad.bpt"]["reason"]
    assert not (out / records["bad.bpt"]["folder"]).exists()
    for name in ("a.bpt", "b.bpt", "c.json"):
        record = records[name]
        assert record["status"] == "ok" and record["reason"] is None
        assert set(library.LIBRARY_RECORD_KEYS) <= set(record)
        own = json.loads((out / record["folder"] / "report.json").read_text(encoding="utf-8"))
        assert own == record["report"]
        meshes = {o["mesh"] for o in own["objects"]}
        assert meshes <= {p.name for p in (out / record["folder"]).iterdir()}
        for key, worst in record["worst"].items():
            values = [o[key] for o in own["objects"] if o.get(key) is not None]
            assert worst == (max(values) if values else None)
    assert len(records["a.bpt"]["report"]["objects"]) == 4  # 2 bases, 2 elber offsets
    assert_nothing_partial(out)


def test_a_model_s_record_is_what_a_single_run_reports(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out, single = tmp_path / "out", tmp_path / "single"
    assert run("diagnose", models / "a.bpt", models / "b.bpt", *FAST, "--out", out,
               "--workers", "2").returncode == 0
    assert run("diagnose", models / "a.bpt", *FAST, "--out", single).returncode == 0
    alone = library_report(single)
    gathered = by_file(library_report(out))["a.bpt"]["report"]
    assert "models" not in alone  # one input: today's report, not a library's
    for key in ("seconds", "input"):
        alone.pop(key), gathered.pop(key)
    for record in alone["objects"] + gathered["objects"]:
        record.pop("timings")
    assert gathered == alone
    assert sorted(p.name for p in (out / "a.bpt").iterdir()) == sorted(
        p.name for p in single.iterdir())


def test_the_index_lists_every_model_sortably_with_links_that_resolve(tmp_path):
    models = write_library(tmp_path / "models")
    out = tmp_path / "out"
    run("diagnose", models, *FAST, "--out", out, "--workers", "2")
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count("<tr><td") == 4
    links = re.findall(r'href="([^"]+)"', page)
    assert len(links) == 3 and all((out / link).is_file() for link in links)
    assert "addEventListener(\"click\"" in page and "<script src" not in page
    assert "http" not in page  # no external assets


def test_a_killed_worker_s_model_is_retried_once_then_failed(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out = tmp_path / "out"
    result = run("diagnose", models, *FAST, "--out", out, "--workers", "2",
                 env={library.KILL_VARIABLE: "b.bpt"})
    assert result.returncode == 1, result.stderr
    records = by_file(library_report(out))
    assert records["b.bpt"]["status"] == "failed" and records["b.bpt"]["attempts"] == 2
    assert "worker process ended abruptly" in records["b.bpt"]["reason"]
    assert {records[n]["status"] for n in ("a.bpt", "c.json")} == {"ok"}
    assert not (out / "b.bpt").exists()
    assert_nothing_partial(out)


def test_a_worker_killed_once_is_retried_in_a_fresh_pool(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out = tmp_path / "out"
    result = run("diagnose", models, *FAST, "--out", out, "--workers", "2",
                 env={library.KILL_VARIABLE: "b.bpt@1"})
    assert result.returncode == 0, result.stderr
    records = by_file(library_report(out))
    assert records["b.bpt"]["status"] == "ok" and records["b.bpt"]["attempts"] == 2
    assert (out / "b.bpt" / "report.json").is_file()
    assert {records[n]["attempts"] for n in ("a.bpt", "c.json")} == {1}
    assert_nothing_partial(out)


def test_a_rerun_redoes_only_the_model_that_changed(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out = tmp_path / "out"
    command = ("diagnose", models, *FAST, "--out", out, "--workers", "2")
    assert run(*command).returncode == 0
    first = by_file(library_report(out))
    patches = bpt.read(TEAPOT)
    (models / "b.bpt").write_text(bpt_text(patches[5:6]))  # new content, same name
    stale = out / f"{library.PARTIAL}a.bpt"  # as a run killed itself would leave it
    stale.mkdir()
    (stale / "half.ply").write_text("half written")
    result = run(*command)
    assert not stale.exists()
    assert result.returncode == 0, result.stderr
    second = library_report(out)
    assert second["counts"]["inspected"] == 1 and second["counts"]["unchanged"] == 2
    again = by_file(second)
    for name in ("a.bpt", "c.json"):
        assert again[name] == first[name]  # kept as it was, inspected_at included
    assert again["b.bpt"]["inspected_at"] > first["b.bpt"]["inspected_at"]
    assert again["b.bpt"]["content_hash"] != first["b.bpt"]["content_hash"]
    assert again["b.bpt"]["report"] != first["b.bpt"]["report"]
    # other options: a new hash for every model, all redone
    result = run("diagnose", models, "--distance", "0.2", "--methods", "elber", "--out", out,
                 "--workers", "2")
    assert library_report(out)["counts"]["inspected"] == 3
    assert_nothing_partial(out)


def test_one_worker_runs_in_the_command_s_process_with_the_same_records(tmp_path):
    models = write_library(tmp_path / "models")
    one, two = tmp_path / "one", tmp_path / "two"
    assert run("diagnose", models, *FAST, "--out", one, "--workers", "1").returncode == 1
    assert run("diagnose", models, *FAST, "--out", two, "--workers", "2").returncode == 1
    first, second = by_file(library_report(one)), by_file(library_report(two))
    assert set(first) == set(second)
    for name in first:
        assert first[name]["status"] == second[name]["status"]
        assert first[name]["reason"] == second[name]["reason"]
        assert first[name]["worst"] == second[name]["worst"]


def test_globs_and_repeated_inputs_give_each_model_once(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out = tmp_path / "out"
    (models / "sub").mkdir()
    exchange.write(models / "sub" / "report.json", bpt.read(TEAPOT)[9:10])
    result = run("diagnose", str(models / "*.bpt"), models / "a.bpt", models / "sub", *FAST,
                 "--out", out, "--workers", "2", env={"OFFSET_INSPECTOR_PROGRESS_AFTER": "0"})
    assert result.returncode == 0, result.stderr
    records = by_file(library_report(out))
    assert sorted(records) == ["a.bpt", "b.bpt", "report.json"]
    assert records["report.json"]["folder"] != "report.json"  # the library's own file kept
    assert (out / records["report.json"]["folder"] / "report.json").is_file()
    # progress lines as batch/progress.py prints them, the last one at 3/3
    assert "offset_inspector: progress: models 3/3 (100 %)" in result.stderr


@pytest.mark.parametrize("inputs, reason", [
    (("models", "missing.bpt"), "missing.bpt: no such file or folder"),
    (("models/*.stp",), "the pattern matches no model file"),
    (("empty",), "a folder with no model file in it"),
])
def test_a_library_naming_nothing_is_refused_before_any_work(tmp_path, inputs, reason):
    write_library(tmp_path / "models")
    (tmp_path / "empty").mkdir()
    out = tmp_path / "out"
    result = run("diagnose", *(str(tmp_path / i) for i in inputs), *FAST, "--out", out)
    assert_refused(result, reason)
    assert not out.exists()


def test_a_bad_option_of_a_library_is_refused_before_any_work(tmp_path):
    models = write_library(tmp_path / "models")
    out = tmp_path / "out"
    assert_refused(run("diagnose", models, "--distance", "0", "--out", out), "distance")
    assert_refused(run("diagnose", models, *FAST, "--out", out, "--workers", "0"),
                   "--workers")
    assert not out.exists()


@given(st.binary(max_size=64), st.binary(max_size=64), st.floats(-10, 10).filter(bool),
       st.floats(-10, 10).filter(bool))
def test_the_content_hash_changes_with_the_bytes_and_the_options(tmp_path_factory, first,
                                                                  second, d1, d2):
    folder = tmp_path_factory.mktemp("hash")
    a, b = folder / "a.bpt", folder / "b.bpt"
    a.write_bytes(first)
    b.write_bytes(second)
    version = library.package_version()
    hash_of = library.content_hash
    assert (hash_of(a, {"distance": d1}, version) == hash_of(b, {"distance": d2}, version)) \
        == (first == second and d1 == d2)
    assert hash_of(a, {"distance": d1}, version) != hash_of(a, {"distance": d1}, version + "+1")


@pytest.mark.skipif(not HAS_BPY, reason="the bpy module is not installed")
def test_a_rendered_library_links_each_model_s_page(tmp_path):
    models = write_library(tmp_path / "models", bad=False)
    out = tmp_path / "out"
    result = run("render", models / "a.bpt", models / "b.bpt", *FAST, "--diagnostic", "cusp",
                 "--out", out, "--workers", "2")
    assert result.returncode == 0, result.stderr
    records = by_file(library_report(out))
    for record in records.values():
        folder = out / record["folder"]
        assert (folder / "index.html").is_file()
        assert [p for p in folder.iterdir() if p.suffix == ".png"]
    links = re.findall(r'href="([^"]+)"', (out / "index.html").read_text(encoding="utf-8"))
    assert sorted(links) == ["a.bpt/index.html", "b.bpt/index.html"]
