"""``nesyctl eval-parse``: the keyword baseline and a real embedded model on a small labelled file."""

from __future__ import annotations

import argparse
import json

import pytest

from nesyctl.cli import eval_parse
from nesyctl.errors import ConfigError
from nesyctl.language import generate

ITEMS = 21


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="nesyctl")
    eval_parse.add_parser(parser.add_subparsers())
    args = parser.parse_args(["eval-parse", *argv])
    return args.func(args)


@pytest.fixture()
def labelled_file(tmp_path):
    path = tmp_path / "items.jsonl"
    path.write_text("".join(json.dumps(item) + "\n" for item in generate(ITEMS, seed=3, split="eval")))
    return path


def test_keyword_text_report(labelled_file, capsys):
    assert _run(["--input", str(labelled_file), "--model", "keyword"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("model keyword") and f"/{ITEMS})" in out and "confusion" in out
    assert f"eval-parse: {ITEMS}/{ITEMS}" in err  # progress goes to stderr


def test_keyword_json_with_limit(labelled_file, capsys):
    assert _run(["--input", str(labelled_file), "--model", "keyword", "--json", "--limit", "5"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["model"] == "keyword" and report["total"] == 5
    assert sum(map(sum, report["confusion"])) == 5


def test_malformed_input_is_a_user_error(tmp_path):
    path = tmp_path / "bad.jsonl"
    path.write_text('{"instruction": "x"}\n')
    with pytest.raises(ConfigError, match=r"bad\.jsonl:1: missing field 'relation'"):
        _run(["--input", str(path), "--model", "keyword"])


@pytest.mark.slow
def test_embedded_model_through_the_symbolic_layer(smollm2_backend, labelled_file, capsys):
    assert _run(["--input", str(labelled_file), "--model", "smollm2", "--json", "--limit", "8"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["model"] == "smollm2" and report["total"] == 8
    assert sum(map(sum, report["confusion"])) == 8
    assert report["latency_ms"]["median"] > 0.0  # the model really ran
