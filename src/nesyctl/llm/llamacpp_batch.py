"""Many prompts in one llama.cpp context at once: each in its own KV sequence, decoded in lockstep.

A sweep's episodes are independent, so their decisions can share the model's forward passes: where a
single-token decode is bound by reading the weights, a batch of one token from each of 20 sequences costs little
more than one (where it is bound by arithmetic, as on a 2-core AVX2 CPU, nearly 20 times one: docs/sweeps.md).
For a batch of prompts, :class:`BatchDecoder`

1. keeps their longest common token prefix in sequence 0 (the warm cache the sequential path uses too) and
   copies it into sequences 1..B, each its own KV stream - or, for a prompt that a sequence kept from an
   earlier batch holds more of (the same episode's previous prompt, up to the state's last numbers), reuses
   that sequence's cells;
2. evaluates every prompt's own suffix in as few ``llama_decode`` calls as ``n_batch`` allows, with logits
   at each prompt's last token only;
3. then either reads the next-token log-probabilities (scoring, first token of each choice) or generates,
   one token per live sequence per decode, each sequence picking its token with its own
   :class:`~nesyctl.llm.constrained.ConstrainedGreedy` (the token llama.cpp's grammar-then-greedy chain would
   pick); text the grammar forces (``{"x": ``) is fed in with that token instead of generated, and a sequence
   ends as soon as its grammar is complete.

Sequences 1..B outlive a call (``held``: the tokens each holds, checked against llama.cpp's cells before use,
since the scorer and llama-cpp-python's own ``eval`` cut them). A batch that would not fit the context or the
sequence ids is split.

A batch of one (the sequential path) goes the same way, so the two decide alike when every token's logits are
the same whatever else a decode holds. llama.cpp computes a decode as ubatches: with a KV stream per sequence,
each ubatch is a run of consecutive sequence ids holding the same number of tokens of each. Its kernels then
give every row the same numbers under four rules kept here: each decode holds parts of one length; every run
has at least two rows and two logits rows (a matrix product of one column takes other kernels - the adapter's
F16 matrices too: a lone one-token part gets a padding row in the sequence next to it, a run with one logits
row asks for logits at its previous token); no prompt piece of one token; and the K-quant tiled matmul off
(:data:`TILED_MATMUL_ENV`). Measured: 40 of 40 coordinate answers identical to one by one for gemma3-270m,
gemma3-270m-nesy and smollm2 (docs/sweeps.md).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from nesyctl.llm.base import longest_common_prefix
from nesyctl.llm.constrained import ConstrainedGreedy, character_tokens
from nesyctl.llm.llamacpp_scoring import (
    MAIN_SEQUENCE,
    ChoiceScorer,
    context_per_sequence,
    copy_sequence,
    log_softmax,
)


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
        self.width = scorer.n_sequences - 2  # sequences 1..width carry the batch (the last: a neighbour to pad)
        self.n_ctx = context_per_sequence(llm, llama_cpp)  # the tokens one sequence holds (fixed at load)
        self.characters = character_tokens(llm)  # for the text a grammar forces (None: never fast-forward)
        self.held: dict[int, np.ndarray] = {}  # sequence -> the tokens its cells hold, least recently used first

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
        """Consecutive groups that fit the sequence ids and each sequence's context."""
        chunks, current = [], []
        for prompt in prompts:
            candidate = [*current, prompt]
            if current and (len(candidate) > self.width or len(prompt) + extra_tokens > self.n_ctx):
                chunks.append(current)
                candidate = [prompt]
            current = candidate
        if current:
            chunks.append(current)
        return chunks

    def _prefill(self, prompts: list[list[int]], on_ready: Callable[[int, np.ndarray], None]) -> list[int]:
        """Bring each prompt into a sequence of its own (:meth:`_place`), in as few decodes as ``n_batch``
        allows; after the decode that holds prompt i's last token, ``on_ready(i, logits row of that token)``.
        Returns each prompt's sequence."""
        places = self._place(prompts)
        prompt_of = {sequence: i for i, (sequence, _) in enumerate(places)}
        pending = [(i, start) for i, (_, start) in enumerate(places)]  # (prompt, next position to evaluate)
        while pending:
            parts, room = [], self.llm.n_batch
            while pending:
                i, start = pending[0]
                end = _piece_end(start, len(prompts[i]), room)
                if end == start:  # no room for a piece of two tokens or more: the next decode
                    break
                pending.pop(0)
                parts.append((places[i][0], prompts[i][start:end], start, end == len(prompts[i])))
                if end < len(prompts[i]):
                    pending.insert(0, (i, end))
                room -= end - start
            for sequence, row in self._decode(parts).items():
                on_ready(prompt_of[sequence], row)
        return [sequence for sequence, _ in places]

    def _place(self, prompts: list[list[int]]) -> list[tuple[int, int]]:
        """(sequence, first position to evaluate) for each prompt: a held sequence whose tokens begin with more
        of the prompt than all the prompts share (its later cells cut), else a fresh one given the shared part
        from sequence 0. Each prompt keeps two tokens or more to evaluate."""
        self._drop_changed()
        shared = _shared_length(prompts)
        places: list[tuple[int, int]] = []  # sequence 0: not placed yet
        fresh: list[int] = []
        for i, prompt in enumerate(prompts):
            tokens, best, reach = np.asarray(prompt, dtype=np.intc), 0, shared
            taken = {sequence for sequence, _ in places}
            for sequence, held in self.held.items():
                common = min(_common_length(held, tokens), len(prompt) - 2)
                if common > reach and sequence not in taken:
                    best, reach = sequence, common
            places.append((best, reach))
            if not best:
                fresh.append(i)
        for sequence, reach in places:
            if sequence:
                self.api.llama_memory_seq_rm(self.memory, sequence, reach, -1)
                self.held[sequence] = self.held.pop(sequence)[:reach]
        if fresh:
            head = _shared_length([prompts[i] for i in fresh])
            self._main_to(prompts[fresh[0]][:head])
            used = {sequence for sequence, _ in places}
            free = [s for s in range(1, self.width + 1) if s not in self.held] + [s for s in self.held if s not in used]
            for i, sequence in zip(fresh, free[:len(fresh)], strict=True):
                copy_sequence(self.api, self.memory, MAIN_SEQUENCE, sequence, head)
                self.held.pop(sequence, None)
                self.held[sequence] = np.asarray(prompts[i][:head], dtype=np.intc)
                places[i] = (sequence, head)
        return places

    def _drop_changed(self) -> None:
        """Forget held sequences whose cells no longer match what they held (cut or reused by other code)."""
        for sequence in list(self.held):
            if self.api.llama_memory_seq_pos_max(self.memory, sequence) != len(self.held[sequence]) - 1:
                self._drop(sequence)

    def _drop(self, sequence: int) -> None:
        self.api.llama_memory_seq_rm(self.memory, sequence, -1, -1)
        self.held.pop(sequence, None)

    def _chunk_logprobs(self, prefixes: list[list[int]]) -> list[np.ndarray]:
        rows: dict[int, np.ndarray] = {}

        def read(i: int, row: np.ndarray) -> None:
            rows[i] = log_softmax(row)

        with self._keeping():
            self._prefill(prefixes, read)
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

        def sample(i: int, row: np.ndarray) -> None:
            if finished[i] is not None:  # its grammar was complete before the prompt was evaluated
                return
            token = samplers[i].pick(row)
            if self.api.llama_vocab_is_eog(self.llm._model.vocab, token):
                finished[i] = "stop"
            else:
                extend(i, [token])

        try:
            with self._keeping():
                for i in range(len(prompts)):
                    extend(i, [])
                sequences = self._prefill([prompt + output for prompt, output in zip(prompts, outputs, strict=True)],
                                          sample)
                prompt_of = {sequence: i for i, sequence in enumerate(sequences)}
                while live := [i for i in range(len(prompts)) if finished[i] is None]:
                    parts = [(sequences[i], feed[i], len(prompts[i]) + len(outputs[i]) - len(feed[i]), True)
                             for i in live]
                    for sequence, row in self._decode(parts).items():
                        sample(prompt_of[sequence], row)
        finally:
            for sampler in samplers:
                sampler.close()
        return [Generated(self._text(prompt, tokens, stop), reason or "length")
                for prompt, tokens, reason in zip(prompts, outputs, finished, strict=True)]

    def _tokens_of(self, text: str) -> list[int]:
        """``text`` as tokens that spell exactly it, or none (then it is generated token by token)."""
        if not text:
            return []
        tokens = self.llm.tokenize(text.encode(), add_bos=False, special=False)
        return tokens if self.llm.detokenize(tokens) == text.encode() else []

    # ---- llama.cpp -------------------------------------------------------------------------------------

    def _decode(self, parts: list[tuple[int, list[int], int, bool]]) -> dict[int, np.ndarray]:
        """``llama_decode`` (sequence, tokens, first position, logits at the last token?) parts, one decode per
        length of part; the logits row of each part that asks for one, by sequence (a view into llama.cpp's
        buffer when one decode sufficed: valid until the next)."""
        by_length: dict[int, list[tuple[int, list[int], int, bool]]] = {}
        for part in parts:
            by_length.setdefault(len(part[1]), []).append(part)
        rows: dict[int, np.ndarray] = {}
        for group in by_length.values():
            for sequence, index in self._decode_group(group).items():
                rows[sequence] = self._logits(index, copy=len(by_length) > 1)
        return rows

    def _decode_group(self, group: list[tuple[int, list[int], int, bool]]) -> dict[int, int]:
        """One decode of parts of equal length; the batch index of each requested logits row, by sequence.

        With a KV stream per sequence, llama.cpp computes each run of consecutive sequence ids as a ubatch of
        its own. Every run gets at least two rows and two logits rows (the module's rules): a lone one-token part
        gets a padding row in the sequence next to it, removed after the decode."""
        pads = self._pads(group)
        padded = {sequence for sequence, _ in pads}
        batch = self.llm._batch.batch
        count, wanted, run_starts = 0, {}, []
        entries = sorted([*group, *((sequence, [group[0][1][0]], position, True) for sequence, position in pads)],
                         key=lambda entry: entry[0])
        for number, (sequence, tokens, start, want) in enumerate(entries):
            if not number or entries[number - 1][0] != sequence - 1:
                run_starts.append(count)
            for offset, token in enumerate(tokens):
                last = want and offset == len(tokens) - 1
                ChoiceScorer._put(batch, count, token, start + offset, [sequence], last)
                if last and sequence not in padded:
                    wanted[sequence] = count
                count += 1
        for first, end in zip(run_starts, [*run_starts[1:], count], strict=True):
            outputs, index = sum(bool(batch.logits[i]) for i in range(first, end)), end - 1
            while outputs < 2 and index >= first:  # logits at the run's last rows too, until two have them
                outputs += not batch.logits[index]
                batch.logits[index] = True
                index -= 1
        batch.n_tokens = count
        try:
            self.llm._ctx.decode(self.llm._batch)
        finally:
            for sequence, position in pads:
                self.api.llama_memory_seq_rm(self.memory, sequence, position, -1)
        for sequence, tokens, start, _ in group:
            if sequence in self.held:
                self.held[sequence] = np.concatenate([self.held[sequence][:start], tokens]).astype(np.intc)
        return wanted

    def _pads(self, parts: list[tuple[int, list[int], int, bool]]) -> list[tuple[int, int]]:
        """(sequence, position) of a padding row for each one-token part that no part of a neighbouring
        sequence joins: in the next sequence (or the one before) with room, after its last cell."""
        if len(parts[0][1]) > 1:
            return []
        occupied, pads = {part[0] for part in parts}, []
        for sequence in sorted(occupied):
            if sequence - 1 in occupied or sequence + 1 in occupied:
                continue
            for neighbour in (sequence + 1, sequence - 1):
                position = int(self.api.llama_memory_seq_pos_max(self.memory, neighbour)) + 1
                if 0 <= neighbour < self.scorer.n_sequences and neighbour not in occupied and position < self.n_ctx:
                    occupied.add(neighbour)
                    pads.append((neighbour, position))
                    break
        return pads

    def _logits(self, index: int, copy: bool = True) -> np.ndarray:
        row = np.ctypeslib.as_array(self.api.llama_get_logits_ith(self.llm._ctx.ctx, index),
                                    shape=(self.llm.n_vocab(),))
        return row.copy() if copy else row

    @contextlib.contextmanager
    def _keeping(self) -> Iterator[None]:
        """Around a batch: the sequences stay held after it, all dropped if it fails midway (their cells are then
        unknown); either way the context's last logits are no longer sequence 0's."""
        try:
            yield
        except BaseException:
            for sequence in list(self.held):
                self._drop(sequence)
            raise
        finally:
            self.llm._requires_eval = True

    def _main_to(self, prefix: list[int]) -> None:
        """Make sequence 0 hold exactly ``prefix`` (evaluating only what the cache lacks, never one token alone)."""
        llm = self.llm
        cached = longest_common_prefix(llm._input_ids.tolist(), prefix)
        if len(prefix) - cached == 1 and cached > 0:
            cached -= 1
        self.scorer._set_main(cached)
        start = cached
        while start < len(prefix):
            end = _piece_end(start, len(prefix), llm.n_batch)
            self._decode_group([(MAIN_SEQUENCE, prefix[start:end], start, False)])
            start = end
        llm.input_ids[cached:len(prefix)] = prefix[cached:]
        llm.n_tokens = len(prefix)
        llm._requires_eval = True  # the context's last logits are not the prefix's

    def _text(self, prompt: list[int], tokens: list[int], stop: tuple[str, ...]) -> str:
        text = self.llm.detokenize(tokens, prev_tokens=prompt).decode("utf-8", "ignore")
        cuts = [text.index(marker) for marker in stop if marker in text]
        return text[:min(cuts)] if cuts else text


def _piece_end(start: int, end: int, room: int) -> int:
    """Where a prompt piece from ``start`` ends with at most ``room`` tokens, neither it nor the rest one token
    long (unless the whole prompt is); ``start`` when no such piece fits."""
    if end - start <= room:
        return end if end - start >= 2 or room >= 2 else start
    take = room - 1 if end - start - room == 1 else room
    return start + take if take >= 2 else start


def _common_length(first: np.ndarray, second: np.ndarray) -> int:
    """Length of the longest common prefix of two token arrays."""
    length = min(len(first), len(second))
    differ = np.flatnonzero(first[:length] != second[:length])
    return int(differ[0]) if len(differ) else length


def _shared_length(prompts: Sequence[list[int]]) -> int:
    """Tokens all prompts share, leaving at least two of each prompt to evaluate in its own sequence (the last
    one's logits are needed, and a piece of one token would take other kernels)."""
    shared = min(len(p) for p in prompts) - 2
    for prompt in prompts[1:]:
        shared = min(shared, longest_common_prefix(prompts[0], prompt))
    return max(shared, 0)
