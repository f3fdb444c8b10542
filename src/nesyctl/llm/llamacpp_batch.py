"""Many prompts in one llama.cpp context at once: each in its own KV sequence, decoded in lockstep.

A sweep's episodes are independent, so their decisions can share the model's forward passes: a single-token
decode is bound by reading the weights, and a batch of one token from each of 20 sequences costs little more
than one. For a batch of prompts, :class:`BatchDecoder`

1. keeps their longest common token prefix in sequence 0 (the warm cache the sequential path uses too) and
   shares its cells with sequences 1..B (``llama_memory_seq_cp``, free in the unified cache);
2. evaluates every prompt's own suffix in as few ``llama_decode`` calls as ``n_batch`` allows, with logits
   at each prompt's last token only;
3. then either reads the next-token log-probabilities (scoring, first token of each choice) or generates,
   one token per live sequence per decode, each sequence picking its token with its own
   :class:`ConstrainedGreedy` (the token llama.cpp's grammar-then-greedy chain would pick).

Sequences 1..B never outlive one call. A batch that would not fit the context or the sequence ids is split.
Results equal the sequential path's up to the last bits of a logit, which a batch shape can change.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from nesyctl.llm.base import longest_common_prefix
from nesyctl.llm.grammars import ROOT_RULE
from nesyctl.llm.llamacpp_scoring import MAIN_SEQUENCE, ChoiceScorer, log_softmax


@dataclass(frozen=True)
class Generated:
    """One sequence's completion."""

    text: str
    finish_reason: str  # "stop" (end of generation or a stop string) or "length"


class BatchDecoder:
    """Batched generation and first-token scoring on one loaded model (not thread-safe: hold its lock)."""

    def __init__(self, llm: Any, llama_cpp: Any, scorer: ChoiceScorer) -> None:
        self.llm, self.api, self.scorer = llm, llama_cpp, scorer
        self.memory = scorer.memory
        self.width = scorer.n_sequences - 1  # sequences 1..width carry the batch

    # ---- public ------------------------------------------------------------------------------------------

    def next_token_logprobs(self, prefixes: Sequence[list[int]]) -> list[np.ndarray]:
        """Log-probabilities of the token after each prefix (each at least one token long)."""
        results: list[np.ndarray] = []
        for chunk in self._chunks(prefixes, extra_tokens=0):
            results.extend(self._chunk_logprobs(chunk))
        return results

    def generate(self, prompts: Sequence[list[int]], gbnf: str | None, max_tokens: int,
                 stop: Sequence[str]) -> list[Generated]:
        """Greedy completions of each prompt (under ``gbnf`` when given), ``max_tokens`` at most each."""
        results: list[Generated] = []
        for chunk in self._chunks(prompts, extra_tokens=max_tokens):
            results.extend(self._generate_chunk(chunk, gbnf, max_tokens, tuple(stop)))
        return results

    # ---- batching ----------------------------------------------------------------------------------------

    def _chunks(self, prompts: Sequence[list[int]], extra_tokens: int) -> list[list[list[int]]]:
        """Consecutive groups that fit the sequence ids and the context (shared prefix counted once)."""
        n_ctx, chunks, current = self.llm.n_ctx(), [], []
        for prompt in prompts:
            candidate = [*current, prompt]
            shared = _shared_length(candidate)
            cells = shared + sum(len(p) - shared + extra_tokens for p in candidate)
            if current and (len(candidate) > self.width or cells > n_ctx):
                chunks.append(current)
                candidate = [prompt]
            current = candidate
        if current:
            chunks.append(current)
        return chunks

    def _prefill(self, prompts: list[list[int]], on_ready: Callable[[int, int], None]) -> None:
        """Bring prompt i into sequence i + 1, in as few decodes as ``n_batch`` allows; after the decode that
        holds a prompt's last token, ``on_ready(i, batch index of that token)``."""
        shared = _shared_length(prompts)
        self._main_to(prompts[0][:shared])
        for i in range(len(prompts)):
            self.api.llama_memory_seq_rm(self.memory, i + 1, -1, -1)
            self.api.llama_memory_seq_cp(self.memory, MAIN_SEQUENCE, i + 1, 0, shared)
        pending = [(i, shared) for i in range(len(prompts))]  # (prompt, next position to evaluate)
        while pending:
            parts, room = [], self.llm.n_batch
            while pending and room > 0:
                i, start = pending.pop(0)
                take = prompts[i][start:start + room]
                parts.append((i + 1, take, start, start + len(take) == len(prompts[i])))
                if start + len(take) < len(prompts[i]):
                    pending.insert(0, (i, start + len(take)))
                room -= len(take)
            for sequence, index in self._decode(parts).items():
                on_ready(sequence - 1, index)

    def _chunk_logprobs(self, prefixes: list[list[int]]) -> list[np.ndarray]:
        rows: dict[int, np.ndarray] = {}

        def read(i: int, index: int) -> None:
            rows[i] = log_softmax(self._logits(index))

        try:
            self._prefill(prefixes, read)
        finally:
            self._release(len(prefixes))
        return [rows[i] for i in range(len(prefixes))]

    def _generate_chunk(self, prompts: list[list[int]], gbnf: str | None, max_tokens: int,
                        stop: tuple[str, ...]) -> list[Generated]:
        samplers = [ConstrainedGreedy(self.api, self.llm._model.vocab, self.llm.n_vocab(), gbnf) for _ in prompts]
        outputs: list[list[int]] = [[] for _ in prompts]
        finished: list[str | None] = [None] * len(prompts)

        def sample(i: int, index: int) -> None:
            token = samplers[i].pick(self._logits(index, copy=False))
            if self.api.llama_vocab_is_eog(self.llm._model.vocab, token):
                finished[i] = "stop"
                return
            outputs[i].append(token)
            if any(marker in self._text(prompts[i], outputs[i], ()) for marker in stop):
                finished[i] = "stop"
            elif len(outputs[i]) >= max_tokens:
                finished[i] = "length"

        try:
            self._prefill(prompts, sample)
            while live := [i for i in range(len(prompts)) if finished[i] is None]:
                parts = [(i + 1, [outputs[i][-1]], len(prompts[i]) + len(outputs[i]) - 1, True) for i in live]
                for sequence, index in self._decode(parts).items():
                    sample(sequence - 1, index)
        finally:
            for sampler in samplers:
                sampler.close()
            self._release(len(prompts))
        return [Generated(self._text(prompt, tokens, stop), reason or "length")
                for prompt, tokens, reason in zip(prompts, outputs, finished, strict=True)]

    # ---- llama.cpp -------------------------------------------------------------------------------------

    def _decode(self, parts: list[tuple[int, list[int], int, bool]]) -> dict[int, int]:
        """One ``llama_decode`` of (sequence, tokens, first position, logits at the last token?) parts; the
        batch index of each requested logits row, by sequence (valid until the next decode)."""
        batch = self.llm._batch.batch
        count, wanted = 0, {}
        for sequence, tokens, start, want in parts:
            for offset, token in enumerate(tokens):
                last = want and offset == len(tokens) - 1
                ChoiceScorer._put(batch, count, token, start + offset, [sequence], last)
                if last:
                    wanted[sequence] = count
                count += 1
        batch.n_tokens = count
        self.llm._ctx.decode(self.llm._batch)
        return wanted

    def _logits(self, index: int, copy: bool = True) -> np.ndarray:
        row = np.ctypeslib.as_array(self.api.llama_get_logits_ith(self.llm._ctx.ctx, index),
                                    shape=(self.llm.n_vocab(),))
        return row.copy() if copy else row

    def _release(self, count: int) -> None:
        """Drop the batch's sequences; the context's last logits are no longer sequence 0's."""
        for sequence in range(MAIN_SEQUENCE + 1, MAIN_SEQUENCE + 1 + count):
            self.api.llama_memory_seq_rm(self.memory, sequence, -1, -1)
        self.llm._requires_eval = True

    def _main_to(self, prefix: list[int]) -> None:
        """Make sequence 0 hold exactly ``prefix`` (evaluating only what the cache lacks)."""
        llm = self.llm
        cached = longest_common_prefix(llm._input_ids.tolist(), prefix)
        self.scorer._set_main(cached)
        if cached < len(prefix):
            llm.eval(prefix[cached:])

    def _text(self, prompt: list[int], tokens: list[int], stop: tuple[str, ...]) -> str:
        text = self.llm.detokenize(tokens, prev_tokens=prompt).decode("utf-8", "ignore")
        cuts = [text.index(marker) for marker in stop if marker in text]
        return text[:min(cuts)] if cuts else text


def _shared_length(prompts: Sequence[list[int]]) -> int:
    """Tokens all prompts share, leaving at least one of each prompt to evaluate (its logits are needed)."""
    shared = min(len(p) for p in prompts) - 1
    for prompt in prompts[1:]:
        shared = min(shared, longest_common_prefix(prompts[0], prompt))
    return max(shared, 0)


class ConstrainedGreedy:
    """Greedy decoding under a GBNF grammar: the token llama.cpp's grammar-then-greedy chain picks, found by
    asking the grammar about the most likely tokens only.

    The grammar judges the ``SHORTLIST`` most likely tokens; the best one it allows is the most likely allowed
    token of the whole vocabulary, unless it ties with the shortlist's least likely token or none is allowed,
    and only then is the grammar applied to every token. With Gemma's 262k-token vocabulary a full grammar
    pass costs about 40 ms, the shortlist about 1 ms. ``shortlist=False``: always the full pass.
    """

    SHORTLIST = 64

    def __init__(self, api: Any, vocab: Any, n_vocab: int, gbnf: str | None, shortlist: bool = True) -> None:
        self.api, self.n_vocab, self.shortlist = api, n_vocab, shortlist
        self.grammar = (api.llama_sampler_init_grammar(vocab, gbnf.encode("utf-8"), ROOT_RULE.encode("utf-8"))
                        if gbnf is not None else None)
        size = min(self.SHORTLIST, n_vocab)
        self._few = np.zeros(size, dtype=np.dtype([("id", np.intc), ("logit", np.single), ("p", np.single)],
                                                  align=True))
        self._few_array = api.llama_token_data_array(data=self._few.ctypes.data_as(api.llama_token_data_p),
                                                     size=size, selected=-1, sorted=False)
        self._all: Any = None

    def pick(self, logits: np.ndarray) -> int:
        """The next token for these logits; the grammar (if any) advances past it."""
        if self.grammar is None:
            return int(np.argmax(logits))
        token = self._best_of_shortlist(logits) if self.shortlist else None
        if token is None:
            token = self._best_allowed(logits)
        self.api.llama_sampler_accept(self.grammar, token)
        return token

    def close(self) -> None:
        if self.grammar is not None:
            self.api.llama_sampler_free(self.grammar)
            self.grammar = None

    def _best_of_shortlist(self, logits: np.ndarray) -> int | None:
        size = len(self._few)
        top = np.argpartition(logits, -size)[-size:] if size < len(logits) else np.arange(len(logits))
        top = top[np.lexsort((top, -logits[top]))]  # most likely first; equal logits: lower id first
        self._few["id"], self._few["logit"], self._few["p"] = top, logits[top], 0.0
        self._few_array.size, self._few_array.selected, self._few_array.sorted = size, -1, False
        self.api.llama_sampler_apply(self.grammar, ctypes.byref(self._few_array))
        allowed = np.flatnonzero(np.isfinite(self._few["logit"]))
        if not len(allowed) or (size < len(logits) and logits[top[allowed[0]]] <= logits[top[-1]]):
            return None
        return int(top[allowed[0]])

    def _best_allowed(self, logits: np.ndarray) -> int:
        from llama_cpp._internals import LlamaTokenDataArray

        if self._all is None:
            self._all = LlamaTokenDataArray(n_vocab=self.n_vocab)
        self._all.copy_logits(logits)
        self.api.llama_sampler_apply(self.grammar, ctypes.byref(self._all.candidates))
        return int(np.argmax(self._all.candidates_data.logit))
