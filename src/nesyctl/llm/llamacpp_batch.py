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
   :class:`~nesyctl.llm.constrained.ConstrainedGreedy` (the token llama.cpp's grammar-then-greedy chain would
   pick); text the grammar forces (``{"x": ``) is fed in with that token instead of generated, and a sequence
   ends as soon as its grammar is complete.

Sequences 1..B never outlive one call. A batch that would not fit the context or the sequence ids is split.
Results equal the sequential path's up to the last bits of a logit, which a batch shape can change.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from nesyctl.llm.base import longest_common_prefix
from nesyctl.llm.constrained import ConstrainedGreedy, character_tokens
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
        self.characters = character_tokens(llm)  # for the text a grammar forces (None: never fast-forward)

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
        samplers = [ConstrainedGreedy(self.api, self.llm._model.vocab, self.llm.n_vocab(), gbnf,
                                      characters=self.characters) for _ in prompts]
        outputs: list[list[int]] = [[] for _ in prompts]  # tokens after each prompt
        feed: list[list[int]] = [[] for _ in prompts]  # the last of them, to evaluate at the next decode
        finished: list[str | None] = [None] * len(prompts)

        def extend(i: int, tokens: list[int]) -> None:
            """Append tokens (the one picked, then the text the grammar forces) and see whether i is done."""
            text, complete = samplers[i].forced()
            spelled = self._tokens_of(text)
            forced = spelled[: max(0, max_tokens - len(outputs[i]) - len(tokens))]
            for token in forced:
                samplers[i].accept(token)
            outputs[i].extend([*tokens, *forced])
            feed[i] = [*tokens, *forced]
            fed_all = len(forced) == len(spelled) and bool(spelled) == bool(text)  # else the text still lacks it
            if any(marker in self._text(prompts[i], outputs[i], ()) for marker in stop) or (complete and fed_all):
                finished[i] = "stop"
            elif len(outputs[i]) >= max_tokens:
                finished[i] = "length"

        def sample(i: int, index: int) -> None:
            if finished[i] is not None:  # its grammar was complete before the prompt was evaluated
                return
            token = samplers[i].pick(self._logits(index, copy=False))
            if self.api.llama_vocab_is_eog(self.llm._model.vocab, token):
                finished[i] = "stop"
            else:
                extend(i, [token])

        try:
            for i in range(len(prompts)):
                extend(i, [])
            self._prefill([prompt + output for prompt, output in zip(prompts, outputs, strict=True)], sample)
            while live := [i for i in range(len(prompts)) if finished[i] is None]:
                parts = [(i + 1, feed[i], len(prompts[i]) + len(outputs[i]) - len(feed[i]), True) for i in live]
                for sequence, index in self._decode(parts).items():
                    sample(sequence - 1, index)
        finally:
            for sampler in samplers:
                sampler.close()
            self._release(len(prompts))
        return [Generated(self._text(prompt, tokens, stop), reason or "length")
                for prompt, tokens, reason in zip(prompts, outputs, finished, strict=True)]

    def _tokens_of(self, text: str) -> list[int]:
        """``text`` as tokens that spell exactly it, or none (then it is generated token by token)."""
        if not text:
            return []
        tokens = self.llm.tokenize(text.encode(), add_bos=False, special=False)
        return tokens if self.llm.detokenize(tokens) == text.encode() else []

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
