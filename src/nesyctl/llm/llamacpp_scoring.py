"""Likelihood scoring of a few fixed continuations in llama.cpp, in one or two forward passes, reusing the KV cache.

The symbolic layer asks, at every control step, "which of right_of / left_of / above / below / none follows
this prompt?", with a long few-shot prefix that never changes and a short suffix that does. Scoring does:

1. tokenize ``prompt + choice`` for each choice and take the longest token prefix ``P`` they all share with
   the prompt (so a choice that merges with the prompt's last characters is still compared like with like);
2. keep the part of ``P`` already in the KV cache (sequence 0) and evaluate only the rest;
3. in one more ``llama_decode``, evaluate each multi-token choice (minus its last token) in its own KV
   sequence that starts as a copy of ``P``'s (:func:`copy_sequence`), with logits at every position;
4. score = log p(first token | P) + sum of log p(next token | ...), then drop the extra sequences.

Choices of one token need no evaluation at all. The context must be made with several sequences
(:func:`multi_sequence_context`); otherwise, or when a batch would be too large, the extra tokens are
evaluated one choice at a time, which gives the same numbers.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from nesyctl.llm.base import longest_common_prefix

SCORING_SEQUENCES = 32  # KV sequences per context (default): 0 for the prompt, then choices or batched prompts,
MAIN_SEQUENCE = 0  # and a spare last one, where a padding row may go (llamacpp_batch)
# llama.cpp's K-quant "tiled" matmul takes batches of 8 rows or more and ggml's dot products the rest, which sum
# in another order: a prompt's logits then depended on how many tokens each decode held. Off, every K-quant
# matmul takes the dot products (read once per process, before the first matmul; a user's setting is kept).
TILED_MATMUL_ENV = "GGML_CPU_TILED_MM"


@contextlib.contextmanager
def patched_defaults(llama_cpp: Any, factory: str, **settings: Any) -> Iterator[None]:
    """While a ``Llama`` is constructed, make llama-cpp-python's default-parameter ``factory`` (e.g.
    ``"llama_context_default_params"``) return its parameters with ``settings`` applied: llama-cpp-python exposes
    none of these, so the factory is wrapped for the duration (callers hold the model-loading lock)."""
    module = llama_cpp.llama_cpp
    original = getattr(module, factory)

    def with_settings() -> Any:
        params = original()
        for name, value in settings.items():
            setattr(params, name, value)
        return params

    setattr(module, factory, with_settings)
    try:
        yield
    finally:
        setattr(module, factory, original)


def multi_sequence_context(llama_cpp: Any,
                           sequences: int = SCORING_SEQUENCES) -> contextlib.AbstractContextManager[None]:
    """While a ``Llama`` is constructed, make its context hold ``sequences``, each in its own KV stream (the
    context's ``n_ctx`` is then shared by them: pass ``sequences`` times the per-sequence size).

    In a unified cache the sequences' cells interleave, and the attention's sums over them group differently
    with the batch's order and size: one stream per sequence keeps each sequence's cells in position order."""
    return patched_defaults(llama_cpp, "llama_context_default_params", n_seq_max=sequences, kv_unified=False)


def copy_sequence(llama_cpp: Any, memory: Any, source: int, target: int, length: int) -> None:
    """Make sequence ``target`` hold the first ``length`` tokens of ``source`` (streams copy whole, then cut)."""
    llama_cpp.llama_memory_seq_rm(memory, target, -1, -1)
    llama_cpp.llama_memory_seq_cp(memory, source, target, -1, -1)
    llama_cpp.llama_memory_seq_rm(memory, target, length, -1)


def context_per_sequence(llm: Any, llama_cpp: Any) -> int:
    """The tokens one sequence of ``llm``'s context can hold."""
    return int(llama_cpp.llama_n_ctx_seq(llm._ctx.ctx))


def split_choices(prompt_tokens: list[int], continuations: Sequence[list[int]]) -> tuple[int, list[list[int]]]:
    """The longest token prefix every ``prompt + choice`` shares with the prompt, and each choice's tokens after
    it (a choice that merges with the prompt's last characters is still compared like with like)."""
    shared = min([len(prompt_tokens)] + [longest_common_prefix(full, prompt_tokens) for full in continuations])
    return shared, [full[shared:] for full in continuations]


def log_softmax(logits: np.ndarray) -> np.ndarray:
    """Natural-log probabilities from raw logits, in float64 for stable sums."""
    shifted = logits.astype(np.float64) - float(np.max(logits))
    return shifted - np.log(np.sum(np.exp(shifted)))


class ChoiceScorer:
    """Scores continuations of prompts on one loaded ``llama_cpp.Llama`` (not thread-safe: hold its lock)."""

    def __init__(self, llm: Any, llama_cpp: Any) -> None:
        self.llm = llm
        self.api = llama_cpp
        self.memory = llama_cpp.llama_get_memory(llm._ctx.ctx)
        self.n_sequences = int(llama_cpp.llama_n_seq_max(llm._ctx.ctx))
        self.prefix_key: tuple[int, ...] = ()  # the prefix whose next-token log-probs are memoized
        self.prefix_logprobs: np.ndarray | None = None

    def score(self, prompt_tokens: list[int], continuations: Sequence[list[int]],
              first_token_only: bool = False) -> tuple[list[float], int]:
        """Summed log-probs of each continuation's tokens after the shared prefix, and the cached count.

        ``continuations`` are the tokens of ``prompt + choice``; with ``first_token_only`` (and distinct first
        tokens) only each choice's first token is scored, which needs no evaluation of the choices.
        """
        shared, suffixes = split_choices(prompt_tokens, continuations)
        if shared == 0:
            raise ValueError("scoring needs a non-empty prompt (the model has no token to condition on)")
        prefix = prompt_tokens[:shared]
        distinct = len({suffix[0] for suffix in suffixes}) == len(suffixes)
        extra = [] if first_token_only and distinct else [i for i, s in enumerate(suffixes) if len(s) > 1]
        cached, first, rows = self._evaluate(prefix, [suffixes[i][:-1] for i in extra])
        scores = [float(first[suffix[0]]) for suffix in suffixes]
        for index, choice_rows in zip(extra, rows, strict=True):
            targets = suffixes[index][1:]
            scores[index] += sum(float(log_softmax(row)[token]) for row, token in zip(choice_rows, targets,
                                                                                      strict=True))
        return scores, cached

    def prefill(self, tokens: list[int]) -> None:
        """Evaluate ``tokens`` into sequence 0, unless it already starts with them (then nothing changes)."""
        if longest_common_prefix(self.llm._input_ids.tolist(), tokens) < len(tokens):
            self._evaluate(tokens, [])

    # ---- evaluation ----------------------------------------------------------------------------------

    def _evaluate(self, prefix: list[int],
                  branches: list[list[int]]) -> tuple[int, np.ndarray, list[np.ndarray]]:
        """Bring sequence 0 to ``prefix`` and evaluate each branch after it; returns
        (tokens reused from the cache, log-probs after the prefix, logits rows per branch)."""
        llm = self.llm
        cached = longest_common_prefix(llm._input_ids.tolist(), prefix)
        memo_valid = cached == len(prefix) and self.prefix_key == tuple(prefix)
        start = len(prefix) if memo_valid else min(cached, len(prefix) - 1)
        if start < len(prefix):
            self._set_main(start)
            llm.eval(prefix[start:])
            self._remember(prefix)
        if not branches:
            return start, self.prefix_logprobs, []
        if len(branches) >= self.n_sequences - 1 or sum(len(branch) for branch in branches) > llm.n_batch:
            return start, self.prefix_logprobs, [self._one_branch(len(prefix), b) for b in branches]
        return start, self.prefix_logprobs, self._branches(len(prefix), branches)

    def _branches(self, start: int, branches: list[list[int]]) -> list[np.ndarray]:
        """Each branch after sequence 0's first ``start`` tokens, in its own sequence, in one decode."""
        llm = self.llm
        sequences = list(range(MAIN_SEQUENCE + 1, MAIN_SEQUENCE + 1 + len(branches)))
        batch, count = llm._batch.batch, 0
        for sequence, branch in zip(sequences, branches, strict=True):
            copy_sequence(self.api, self.memory, MAIN_SEQUENCE, sequence, start)
            for offset, token in enumerate(branch):
                self._put(batch, count, token, start + offset, [sequence], True)
                count += 1
        batch.n_tokens = count
        try:
            llm._ctx.decode(llm._batch)
            logits = np.ctypeslib.as_array(llm._ctx.get_logits(), shape=(count, llm.n_vocab())).copy()
        finally:  # the choice sequences never outlive one call
            for sequence in sequences:
                self.api.llama_memory_seq_rm(self.memory, sequence, -1, -1)
        llm._requires_eval = True  # the last logits row is a choice's, not the prompt's
        rows, row = [], 0
        for branch in branches:
            rows.append(logits[row:row + len(branch)])
            row += len(branch)
        return rows

    def _one_branch(self, start: int, branch: list[int]) -> np.ndarray:
        """Fallback: evaluate one branch in sequence 0 after ``start`` tokens, logits at every position."""
        llm = self.llm
        self._set_main(start)
        llm._batch.set_batch(batch=branch, n_past=start, logits_all=True)
        llm._ctx.decode(llm._batch)
        llm.input_ids[start:start + len(branch)] = branch
        llm.n_tokens = start + len(branch)
        llm._requires_eval = True
        return np.ctypeslib.as_array(llm._ctx.get_logits(), shape=(len(branch), llm.n_vocab())).copy()

    def _set_main(self, length: int) -> None:
        """Truncate sequence 0 (tokens and KV cells) to its first ``length`` tokens."""
        self.llm.n_tokens = length
        self.llm._ctx.kv_cache_seq_rm(MAIN_SEQUENCE, length, -1)

    def _remember(self, prefix: list[int]) -> None:
        """Memoize the log-probs after ``prefix``, just evaluated in sequence 0 (the context's last logits)."""
        logits = np.ctypeslib.as_array(self.llm._ctx.get_logits(), shape=(self.llm.n_vocab(),))
        self.prefix_key, self.prefix_logprobs = tuple(prefix), log_softmax(logits)

    @staticmethod
    def _put(batch: Any, index: int, token: int, position: int, sequences: list[int], logits: bool) -> None:
        batch.token[index] = token
        batch.pos[index] = position
        batch.n_seq_id[index] = len(sequences)
        for slot, sequence in enumerate(sequences):
            batch.seq_id[index][slot] = sequence
        batch.logits[index] = logits
