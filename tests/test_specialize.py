"""The relation adapter: its GGUF layout, its training data, and the shipped adapter run by llama.cpp."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from nesyctl.errors import ConfigError, ModelNotFoundError
from nesyctl.specialize.adapter_gguf import gguf_tensor_name, read_lora_gguf, write_lora_gguf
from nesyctl.specialize.config import SpecializeConfig
from nesyctl.specialize.data import training_examples
from nesyctl.symbolic.prompt import RELATION_ANSWER_PREFIX, SPECIALIZED_RELATION_FORMAT

DATA = Path(__file__).resolve().parents[1] / "data"
EVAL_FILE = DATA / "eval_varied.jsonl"
HANDWRITTEN_FILE = DATA / "handwritten_check.jsonl"  # written by hand, not by the generator


def test_peft_names_map_to_llama_cpp_names():
    assert gguf_tensor_name("base_model.model.model.layers.3.mlp.up_proj.lora_A.weight") == "blk.3.ffn_up.weight.lora_a"
    assert gguf_tensor_name("model.layers.17.self_attn.o_proj.lora_B.weight") == "blk.17.attn_output.weight.lora_b"
    with pytest.raises(ConfigError, match="cannot map LoRA tensor"):
        gguf_tensor_name("base_model.model.lm_head.lora_A.weight")


def test_adapter_file_has_the_layout_llama_cpp_reads(tmp_path):
    import gguf

    a, b = np.arange(8, dtype=np.float32).reshape(2, 4), np.ones((6, 2), dtype=np.float32)
    path = write_lora_gguf(tmp_path / "a.gguf", {"model.layers.0.self_attn.q_proj.lora_A.weight": a,
                                                 "model.layers.0.self_attn.q_proj.lora_B.weight": b},
                           alpha=4.0, architecture="gemma3", name="t", metadata={"nesyctl.specialization": "x"})
    reader = gguf.GGUFReader(path)
    fields = {name: field.contents() for name, field in reader.fields.items() if not name.startswith("GGUF.")}
    assert fields["general.type"] == "adapter" and fields["adapter.type"] == "lora"
    assert fields["adapter.lora.alpha"] == 4.0 and fields["nesyctl.specialization"] == "x"
    tensors = {tensor.name: tensor for tensor in reader.tensors}
    assert sorted(tensors) == ["blk.0.attn_q.weight.lora_a", "blk.0.attn_q.weight.lora_b"]
    np.testing.assert_array_equal(np.asarray(tensors["blk.0.attn_q.weight.lora_a"].data).reshape(2, 4), a)
    assert [int(n) for n in tensors["blk.0.attn_q.weight.lora_b"].shape] == [2, 6]  # ggml order: in, out


def test_training_examples_are_seeded_bank_items_in_the_specialized_prompt():
    first, again = training_examples(60, seed=3), training_examples(60, seed=3)
    assert first == again and first != training_examples(60, seed=4)
    held_out = {json.loads(line)["instruction"].lower() for line in EVAL_FILE.read_text().splitlines()}
    for example in first:
        assert example.prompt.startswith("Instruction: ") and example.prompt.endswith(RELATION_ANSWER_PREFIX)
        assert example.answer == example.relation + '"}'
        quoted = example.prompt.split("\n")[0].removeprefix("Instruction: ")
        assert json.loads(quoted).lower() not in held_out  # the instruction, quoted as data


def test_bad_config_is_one_clear_error():
    with pytest.raises(ConfigError, match="steps must be >= 1"):
        SpecializeConfig(steps=0)


@pytest.fixture(scope="session")
def nesy_backend():
    from nesyctl.llm import get_backend

    return get_backend("gemma3-270m-nesy")


def test_shipped_adapter_is_loaded_and_announces_its_prompt_format(nesy_backend):
    assert nesy_backend.specialization == SPECIALIZED_RELATION_FORMAT
    info = nesy_backend.describe()
    assert info["lora_sha256"] and info["specialization"] == SPECIALIZED_RELATION_FORMAT


def test_specialized_model_reads_handwritten_phrasings(nesy_backend):
    from nesyctl.cli.eval_parse import llm_decider
    from nesyctl.language.evaluation import evaluate_parser, load_instructions
    from nesyctl.symbolic import RelationReasoner

    assert RelationReasoner(nesy_backend).specialized
    _, decide = llm_decider("gemma3-270m-nesy")  # the same warm backend (get_backend caches it)
    report = evaluate_parser(load_instructions(HANDWRITTEN_FILE), decide)
    assert report.accuracy >= 0.9, report.to_text()
    assert report.none_recall == 1.0


def test_missing_corrupt_or_truncated_adapter_is_one_clear_error(tmp_path):
    from nesyctl.llm import get_backend
    from nesyctl.llm.embedded import adapter_path, model_path

    base = model_path("gemma3-270m")
    with pytest.raises(ModelNotFoundError, match="LoRA adapter .* does not exist"):
        get_backend(f"gguf:{base}?lora={tmp_path / 'none.gguf'}")
    corrupt = tmp_path / "corrupt.gguf"
    corrupt.write_bytes(b"GGUF" + bytes(64))  # llama.cpp itself would crash on this one
    with pytest.raises(ModelNotFoundError, match="not a LoRA adapter"):
        get_backend(f"gguf:{base}?lora={corrupt}")
    shipped = adapter_path("gemma3-270m-nesy").read_bytes()
    truncated = tmp_path / "truncated.gguf"
    truncated.write_bytes(shipped[: len(shipped) // 2])
    with pytest.raises(ModelNotFoundError, match="truncated"):
        get_backend(f"gguf:{base}?lora={truncated}")
    (tmp_path / "text.gguf").write_text("not a model")
    with pytest.raises(ModelNotFoundError, match="not a GGUF file"):
        get_backend(f"gguf:{base}?lora={tmp_path / 'text.gguf'}")


def test_prompt_format_and_confidence_follow_the_backend_unless_overridden(nesy_backend, smollm2_backend):
    from nesyctl.symbolic import RelationReasoner
    from nesyctl.symbolic.reasoner import FEW_SHOT_MIN_CONFIDENCE, SPECIALIZED_MIN_CONFIDENCE

    specialized, few_shot = RelationReasoner(nesy_backend), RelationReasoner(smollm2_backend)
    assert (specialized.specialized, specialized.min_confidence) == (True, SPECIALIZED_MIN_CONFIDENCE)
    assert (few_shot.specialized, few_shot.min_confidence) == (False, FEW_SHOT_MIN_CONFIDENCE)
    assert not RelationReasoner(nesy_backend, prompt_format="few_shot").specialized
    assert RelationReasoner(nesy_backend, min_confidence=0.9).min_confidence == 0.9
    with pytest.raises(ConfigError, match="prompt_format"):
        RelationReasoner(nesy_backend, prompt_format="chat")


@pytest.mark.parametrize("hardening_round", ["third", "fourth", "fifth"])
def test_a_later_hardening_round_is_mixed_in_only_when_asked_for(hardening_round):
    from nesyctl.language import generator

    categories = getattr(generator, f"{hardening_round.upper()}_HARDENING_CATEGORIES")
    plain, mixed = training_examples(40, seed=3), training_examples(40, seed=3, **{hardening_round: 20})
    assert not [e for e in plain if e.category in categories]
    assert len([e for e in mixed if e.category in categories]) == 20 and len(mixed) == 60


def test_the_program_hardening_rounds_are_mixed_in_only_when_asked_for():
    from nesyctl.scenes.language.hardening import HARDENING_CATEGORIES
    from nesyctl.scenes.language.second_hardening import SECOND_HARDENING_CATEGORIES
    from nesyctl.specialize.data import program_examples

    plain, mixed = program_examples(30, seed=3), program_examples(30, seed=3, hardening=10, second_hardening=8)
    rounds = (*HARDENING_CATEGORIES, *SECOND_HARDENING_CATEGORIES)
    assert not [e for e in plain if e.category in rounds]
    assert len([e for e in mixed if e.category in HARDENING_CATEGORIES]) == 10 and len(mixed) == 48
    assert len([e for e in mixed if e.category in SECOND_HARDENING_CATEGORIES]) == 8
    with_none = program_examples(30, seed=3, extra_none=6)  # and more of the generator's own `none` items
    assert sum(e.relation == "none" for e in with_none) == sum(e.relation == "none" for e in plain) + 6
    with_pairs = program_examples(30, seed=3, guard_contrast=5)  # and the guard pairs, asked for by name
    assert len([e for e in with_pairs if e.category == "guard_contrast"]) == 5 and len(with_pairs) == 35
    assert all(e.answer.endswith("\n") for e in mixed)


class Killed(Exception):
    """Stands for a kill -9 right after a checkpoint is written."""


def test_a_killed_training_run_resumes_to_the_adapter_of_a_run_that_never_stopped(tmp_path):
    from nesyctl.llm.embedded import model_path
    from nesyctl.specialize.train import train_adapter

    base = model_path("gemma3-270m")
    config = SpecializeConfig(examples=6, hardening_examples=0, extended_hardening_examples=0,
                              third_hardening_examples=0, fourth_hardening_examples=0, steps=4, batch_size=2,
                              rank=2, first_layer=17, warmup_steps=1)
    whole = train_adapter(base, tmp_path / "whole.gguf", config, log=lambda line: None, checkpoint_every=1)

    def kill_after_step_2(line: str) -> None:
        if line.startswith("checkpoint: step 2/"):
            raise Killed

    out = tmp_path / "resumed.gguf"
    with pytest.raises(Killed):
        train_adapter(base, out, config, log=kill_after_step_2, checkpoint_every=1)
    assert not out.exists() and (tmp_path / "resumed.gguf.resume.pt").exists()
    with pytest.raises(ConfigError, match="other options"):  # a different run does not pick it up
        train_adapter(base, out, SpecializeConfig(**{**config.__dict__, "steps": 5}), log=lambda line: None)
    lines: list[str] = []
    resumed = train_adapter(base, out, config, log=lines.append, checkpoint_every=1)
    assert lines[0].startswith("resuming at step 3/4") and not (tmp_path / "resumed.gguf.resume.pt").exists()
    assert resumed["final_loss"] == whole["final_loss"]
    assert (whole["resumed_at_steps"], resumed["resumed_at_steps"]) == ([], [2])
    expected, got = read_lora_gguf(tmp_path / "whole.gguf")[0], read_lora_gguf(out)[0]
    assert sorted(got) == sorted(expected) and all(np.array_equal(got[name], expected[name]) for name in expected)


def test_a_corrupt_training_checkpoint_is_one_clear_error(tmp_path):
    from nesyctl.llm.embedded import model_path
    from nesyctl.specialize.train import train_adapter

    (tmp_path / "a.gguf.resume.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match="not a readable training checkpoint.*delete it"):
        train_adapter(model_path("gemma3-270m"), tmp_path / "a.gguf", SpecializeConfig(steps=1))


def test_a_run_can_start_from_an_adapter_of_the_same_shape_and_refuses_one_of_another(tmp_path):
    from nesyctl.llm.base import file_sha256
    from nesyctl.llm.embedded import model_path
    from nesyctl.specialize.train import train_adapter

    base = model_path("gemma3-270m")
    config = SpecializeConfig(examples=6, hardening_examples=0, extended_hardening_examples=0,
                              third_hardening_examples=0, fourth_hardening_examples=0, steps=3, batch_size=2,
                              rank=2, first_layer=17, warmup_steps=1)
    first = tmp_path / "first.gguf"
    train_adapter(base, first, config, log=lambda line: None)
    # a step so small it changes nothing: the result is the starting adapter (a fresh start has lora_b = 0)
    still = SpecializeConfig(**{**config.__dict__, "steps": 1, "learning_rate": 1e-12})
    lines: list[str] = []
    summary = train_adapter(base, tmp_path / "next.gguf", still, log=lines.append, init_adapter=first)
    assert lines[0] == f"starting from the adapter {first}"
    assert summary["init_adapter_sha256"] == file_sha256(first)
    start, got = read_lora_gguf(first)[0], read_lora_gguf(tmp_path / "next.gguf")[0]
    assert any(np.abs(value).max() > 0 for name, value in start.items() if name.endswith("lora_b"))
    assert sorted(got) == sorted(start) and all(np.array_equal(got[name], start[name]) for name in start)
    with pytest.raises(ConfigError, match="does not fit this run.*--rank"):
        train_adapter(base, tmp_path / "other.gguf", SpecializeConfig(**{**config.__dict__, "rank": 4}),
                      log=lambda line: None, init_adapter=first)


def test_a_model_file_passed_as_the_start_adapter_is_one_clear_error(tmp_path):
    from nesyctl.llm.embedded import model_path
    from nesyctl.specialize.train import train_adapter

    base = model_path("gemma3-270m")
    with pytest.raises(ConfigError, match="is not a LoRA adapter GGUF file.*nesyctl specialize"):
        train_adapter(base, tmp_path / "a.gguf", SpecializeConfig(steps=1, first_layer=17), init_adapter=base)
