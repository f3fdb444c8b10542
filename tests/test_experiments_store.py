"""The results folder: durable appends, resume without duplicates, repair after a kill, config refusal."""

from __future__ import annotations

import json

import pytest

from nesyctl.errors import ConfigError
from nesyctl.experiments import provenance
from nesyctl.experiments.grid import NO_MODEL, SweepConfig, record_key
from nesyctl.experiments.store import RESULTS, open_store, read_jsonl, repair_jsonl

CONFIG = SweepConfig(models=("smollm2",), methods=("dl", "llm+dl"), relations=("above", "below"), episodes=3)


def row(method: str, model: str, relation: str, index: int) -> dict:
    return {"method": method, "model": model, "relation": relation, "phrasing": "canonical", "episode": index,
            "success": True, "steps": index + 1}


def fresh_store(tmp_path, config=CONFIG):
    return open_store(tmp_path / "sweep", config, provenance.build_manifest(config.as_dict(), ["test"]))


def test_append_then_reopen_keeps_every_row(tmp_path):
    store = fresh_store(tmp_path)
    for index in range(3):
        store.append(row("dl", NO_MODEL, "above", index))
    resumed = fresh_store(tmp_path)
    assert [r["episode"] for r in resumed.records()] == [0, 1, 2]
    assert resumed.done_keys() == {("dl", NO_MODEL, "above", "canonical", i) for i in range(3)}


def test_truncated_last_line_is_ignored_then_repaired_on_resume(tmp_path):
    store = fresh_store(tmp_path)
    store.append(row("dl", NO_MODEL, "above", 0))
    store.append(row("dl", NO_MODEL, "above", 1))
    with store.results_path.open("a") as handle:  # what a kill -9 in the middle of a write leaves
        handle.write(json.dumps(row("dl", NO_MODEL, "above", 2))[:25])
    assert [r["episode"] for r in store.records()] == [0, 1]  # readable before any repair
    resumed = fresh_store(tmp_path)
    assert resumed.results_path.read_text().endswith("\n")
    resumed.append(row("dl", NO_MODEL, "above", 2))
    lines = resumed.results_path.read_text().splitlines()
    assert [json.loads(line)["episode"] for line in lines] == [0, 1, 2]


def test_repair_of_a_file_whose_only_line_is_partial_empties_it(tmp_path):
    path = tmp_path / RESULTS
    path.write_text('{"method": "dl", "mod')
    assert repair_jsonl(path) == len('{"method": "dl", "mod')
    assert path.read_text() == ""
    assert read_jsonl(path) == []


def test_duplicate_rows_count_once(tmp_path):
    store = fresh_store(tmp_path)
    store.append(row("dl", NO_MODEL, "above", 0) | {"steps": 1})
    store.append(row("dl", NO_MODEL, "above", 0) | {"steps": 99})
    records = store.records()
    assert len(records) == 1 and records[0]["steps"] == 1
    assert {record_key(r) for r in records} == {("dl", NO_MODEL, "above", "canonical", 0)}


def test_a_damaged_line_in_the_middle_is_an_error_not_silently_dropped(tmp_path):
    store = fresh_store(tmp_path)
    store.append(row("dl", NO_MODEL, "above", 0))
    with store.results_path.open("a") as handle:
        handle.write("not json\n")
    store.append(row("dl", NO_MODEL, "above", 1))
    with pytest.raises(ConfigError, match="line 2 is not JSON"):
        store.records()


def test_a_different_config_in_the_same_folder_is_refused(tmp_path):
    fresh_store(tmp_path)
    other = SweepConfig(**(CONFIG.as_dict() | {"episodes": 5}))
    with pytest.raises(ConfigError, match=r"different config \(differs in: episodes\)"):
        fresh_store(tmp_path, other)


def test_manifest_records_what_reproduces_the_run(tmp_path):
    manifest = fresh_store(tmp_path).manifest()
    assert manifest["config"] == CONFIG.as_dict()
    assert manifest["command_line"] == ["test"]
    assert set(provenance.PACKAGES) <= set(manifest["versions"])
    assert manifest["versions"]["numpy"]
    assert manifest["machine"]["cores"] >= 1
    assert manifest["seeds"]["base"] == CONFIG.seed


def test_errors_file_is_separate_from_results(tmp_path):
    store = fresh_store(tmp_path)
    store.append_error({"method": "llm+dl", "model": "smollm2", "relation": "above", "error": "down"})
    assert store.records() == []
    assert store.errors()[0]["error"] == "down"
