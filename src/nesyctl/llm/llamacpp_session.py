"""Scoring a prompt that grows word by word (a program filled slot by slot) in a KV cache of its own.

Scoring each slot through :meth:`LlamaCppBackend.execute` tokenizes the whole prompt and every choice again,
matches the prompt against the KV cache, and runs the output layer over the whole vocabulary, for choices whose
first tokens are all it needs. A :class:`LlamaCppScoringSession` keeps the prompt's tokens as it grows and:

* tokenizes each appended word and each choice once per process, and joins the pieces only where the tokenizer
  agrees: ``tokenize(a + b) == tokenize(a) + tokenize(b)`` for the word before and the word after, and for the
  prompt and its first word (checked once per pair; where it fails, the whole text is tokenized, as before);
* evaluates only the tokens appended since its last call (forced words with the next scored slot, in one
  decode) in a second llama.cpp context on the same weights and adapter (:class:`IncrementalScorer`), whose
  KV cache no other request touches;
* stops that context's graph before the output layer and computes the logits of the choices' first tokens alone
  (:mod:`nesyctl.llm.llamacpp_head`), which equal the full logits bit for bit: checked once per model on its
  first prompt; a model that fails the check gets the full logits instead.

The choices' log-probabilities are renormalized over the choices (their first tokens' logits minus the
log-sum-exp of those logits): the same best choice and :meth:`Response.choice_probabilities` as ``execute``
(``score_mode="first_token"``), without the vocabulary-wide normalizer. Where ``execute`` would sum several tokens
per choice (first tokens that coincide, or ``score_mode="sum"`` with longer choices), :meth:`score` returns None.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from nesyctl.llm.base import Response, ScoringSession, longest_common_prefix
from nesyctl.llm.llamacpp_head import OutputCut, OutputRows
from nesyctl.llm.llamacpp_scoring import MAIN_SEQUENCE, split_choices

CHECK_TOKENS = 16  # the first prompt's most likely next tokens, whose logits the model's check compares


class SessionHost(Protocol):
    """What a session needs of its backend (:class:`nesyctl.llm.llamacpp.LlamaCppBackend`)."""

    path: Path
    loaded: Any  # the model's process-wide warm instance: llm, lock, n_ctx, incremental
    options: Any  # LlamaCppOptions

    def timer(self) -> AbstractContextManager[dict[str, float]]: ...

    def _tokenize(self, text: str) -> list[int]: ...

    def _check_fits(self, needed: int) -> None: ...


class IncrementalScorer:
    """One loaded model's second context (one sequence, the output cut installed) and its token caches.

    Not thread-safe: callers hold the model's lock."""

    def __init__(self, llm: Any, llama_cpp: Any, model_path: Path, n_ctx: int) -> None:
        from llama_cpp import _internals
        from llama_cpp._utils import suppress_stdout_stderr

        self.llm, self.api = llm, llama_cpp
        self.cut = OutputCut(llm.n_embd(), llama_cpp.ggml_backend_sched_eval_callback)
        params = type(llm.context_params).from_buffer_copy(llm.context_params)
        params.n_ctx, params.n_seq_max, params.cb_eval, params.cb_eval_user_data = n_ctx, 1, self.cut.callback, None
        with suppress_stdout_stderr(disable=False):  # llama.cpp's notes on its cache go to stderr whatever verbose says
            self.context = _internals.LlamaContext(model=llm._model, params=params, verbose=False)
        if llm._lora_adapter is not None:  # the same adapter at the same scale as the first context
            adapters = (llama_cpp.llama_adapter_lora_p_ctypes * 1)(llm._lora_adapter)
            scales = (llama_cpp.ctypes.c_float * 1)(llm.lora_scale)
            if llama_cpp.llama_set_adapters_lora(self.context.ctx, adapters, 1, scales):
                raise RuntimeError("llama.cpp could not apply the LoRA adapter to the scoring context")
        self.memory = llama_cpp.llama_get_memory(self.context.ctx)
        self.n_batch = int(params.n_batch)
        self.batch = _internals.LlamaBatch(n_tokens=self.n_batch, embd=0, n_seq_max=1, verbose=False)
        try:
            self.rows: OutputRows | None = OutputRows(model_path, llm.n_embd(), llm.n_vocab())
        except (OSError, ValueError):  # no output matrix ggml can read: the full logits, as execute() has them
            self.rows = None
        self.exact: bool | None = None if self.rows is not None else False  # cut logits == full ones (checked)
        self.tokens: list[int] = []  # what the context's sequence holds
        self._state: tuple[str, np.ndarray] | None = None  # ("hidden" | "logits", row) after self.tokens
        self._pieces: dict[str, list[int]] = {}
        self._joins: dict[tuple[str, str], bool] = {}

    # ---- tokens ----------------------------------------------------------------------------------------

    def piece(self, text: str) -> list[int]:
        """The tokens of ``text`` on its own (no BOS), once per text."""
        if text not in self._pieces:
            self._pieces[text] = self.llm.tokenize(text.encode("utf-8"), add_bos=False, special=True)
        return self._pieces[text]

    def joins(self, left: str, right: str) -> bool:
        """Whether ``left + right`` tokenizes as ``left``'s tokens then ``right``'s, once per pair."""
        key = (left, right)
        if key not in self._joins:
            self._joins[key] = self.piece(left + right) == self.piece(left) + self.piece(right)
        return self._joins[key]

    # ---- evaluation ------------------------------------------------------------------------------------

    def logits_after(self, tokens: list[int], candidates: Sequence[int]) -> tuple[np.ndarray, int]:
        """The logits of ``candidates`` as the token after ``tokens``, and how many tokens the cache reused."""
        cached = self._bring(tokens)
        kind, row = self._state
        if kind == "hidden" and self.rows is not None:
            return self.rows.logits(row, candidates), cached
        return row[np.asarray(candidates, dtype=np.int64)], cached

    def _bring(self, tokens: list[int]) -> int:
        """Make the sequence hold ``tokens`` with the state after the last one; returns the tokens reused."""
        cached = longest_common_prefix(self.tokens, tokens)
        if cached == len(tokens) == len(self.tokens) and self._state is not None:
            return cached
        if self.exact is None:
            self.exact = self._check(tokens)
            return 0
        start = min(cached, len(tokens) - 1)
        self._decode(tokens, start, armed=self.exact)
        return start

    def _decode(self, tokens: list[int], start: int, armed: bool) -> None:
        self.tokens, self._state = self.tokens[:start], None
        self.api.llama_memory_seq_rm(self.memory, MAIN_SEQUENCE, start, -1)
        self.cut.armed = armed
        try:
            for begin in range(start, len(tokens), self.n_batch):  # in execute()'s chunks
                chunk = tokens[begin:begin + self.n_batch]
                self.batch.set_batch(batch=chunk, n_past=begin, logits_all=False)  # logits: the chunk's last
                self.cut.hidden = None
                self.context.decode(self.batch)
                self.tokens = tokens[:begin + len(chunk)]
        finally:
            self.cut.armed = False
        if self.cut.hidden is not None:
            self._state = ("hidden", self.cut.hidden)
        else:  # no cut (disarmed, a stale address, a graph without the tensor): the full logits were computed
            if armed:
                self.cut.missed()
            row = self.api.llama_get_logits_ith(self.context.ctx, -1)
            self._state = ("logits", np.ctypeslib.as_array(row, shape=(self.llm.n_vocab(),)).copy())

    def _check(self, tokens: list[int]) -> bool:
        """Whether the cut's logits equal the full logits after ``tokens`` (at their most likely next tokens),
        both decoded alike (a token's logits depend on how many tokens its decode held: one or more); leaves
        the state after ``tokens`` that later calls will use."""
        self._decode(tokens, 0, armed=False)
        full_state = self._state
        likely = np.argsort(full_state[1])[-CHECK_TOKENS:]
        self._decode(tokens, 0, armed=True)
        kind, row = self._state
        exact = (kind == "hidden" and self.rows is not None
                 and bool(np.array_equal(self.rows.logits(row, likely), full_state[1][likely])))
        if not exact:
            self._state = full_state
        return exact


class LlamaCppScoringSession(ScoringSession):
    """A prompt and the words appended to it, scored in the model's :class:`IncrementalScorer`."""

    def __init__(self, backend: SessionHost, prompt: str, prompt_tokens: list[int]) -> None:
        self.backend = backend
        self.scorer: IncrementalScorer = backend.loaded.incremental
        self.text, self.tokens = prompt, list(prompt_tokens)
        self.last: str | None = None  # the last appended text (None: nothing appended yet)
        self.pieced = True  # whether self.tokens is still the prompt's tokens and the appended pieces
        self._first_joins: dict[str, bool] = {}

    def append(self, text: str) -> None:
        if not text:
            return
        with self.backend.loaded.lock:
            if self.pieced and self._joins(text):
                self.tokens = self.tokens + self.scorer.piece(text)
            else:
                self.pieced = False
                self.tokens = self.backend._tokenize(self.text + text)
            self.text, self.last = self.text + text, text

    def score(self, choices: tuple[str, ...]) -> Response | None:
        with self.backend.loaded.lock, self.backend.timer() as clock:
            if self.pieced and all(self._joins(choice) for choice in choices):
                shared, suffixes = len(self.tokens), [self.scorer.piece(choice) for choice in choices]
            else:
                fulls = [self.backend._tokenize(self.text + choice) for choice in choices]
                shared, suffixes = split_choices(self.tokens, fulls)
            firsts = [suffix[0] for suffix in suffixes if suffix]
            summed = self.backend.options.score_mode == "sum" and any(len(suffix) > 1 for suffix in suffixes)
            if shared == 0 or summed or len(set(firsts)) != len(choices):
                return None  # execute() would sum several tokens per choice
            self.backend._check_fits(shared + 1)
            logits, cached = self.scorer.logits_after(self.tokens[:shared], firsts)
        values = logits.astype(np.float64)
        peak = float(np.max(values))
        normalized = values - (peak + float(np.log(np.sum(np.exp(values - peak)))))
        scores = {choice: float(value) for choice, value in zip(choices, normalized, strict=True)}
        return Response(text=max(scores, key=scores.__getitem__), choice_logprobs=scores, latency_ms=clock["ms"],
                        finish_reason="scored", prompt_tokens=len(self.tokens), cached_tokens=cached)

    def _joins(self, text: str) -> bool:
        """Whether ``text`` tokenizes on its own after the prompt so far (checked on the word before it)."""
        if self.last is not None:
            return self.scorer.joins(self.last, text)
        if text not in self._first_joins:  # after the prompt itself: checked on the whole prompt, once
            joined = self.backend._tokenize(self.text + text)
            self._first_joins[text] = joined == self.tokens + self.scorer.piece(text)
        return self._first_joins[text]


def open_session(backend: SessionHost, prompt: str, llama_cpp: Any) -> LlamaCppScoringSession | None:
    """A session for ``prompt`` on ``backend``'s model, its scorer made on first use; None where llama.cpp cannot
    make the second context (then the caller scores through ``execute``, as without sessions)."""
    loaded = backend.loaded
    with loaded.lock:
        if loaded.incremental is None:
            try:
                loaded.incremental = IncrementalScorer(loaded.llm, llama_cpp, backend.path, loaded.n_ctx)
            except (RuntimeError, ValueError) as error:
                loaded.incremental = f"no scoring context: {error}"
        if not isinstance(loaded.incremental, IncrementalScorer):
            return None
        tokens = backend._tokenize(prompt)
        backend._check_fits(len(tokens) + 1)
    return LlamaCppScoringSession(backend, prompt, tokens)
