"""Greedy decoding under a GBNF grammar, without a full grammar pass per token and without asking the model for
text the grammar forces.

:class:`ConstrainedGreedy` picks the token llama.cpp's grammar-then-greedy chain would pick, asking the grammar
about the most likely tokens only, and says which text the grammar forces next (``{"x": `` at the start of a
coordinate answer, ``, "y": `` after the first number): the decoder feeds that text in with the next decode
instead of generating it one token per decode, and stops as soon as the grammar is complete.
"""

from __future__ import annotations

import ctypes
import re
from typing import Any

import numpy as np

from nesyctl.llm.grammars import ROOT_RULE

# the characters probed for forced text; a grammar that may allow others is never fast-forwarded
ALPHABET = "\t\n\r" + "".join(chr(code) for code in range(0x20, 0x7F))
FORCED_LIMIT = 64  # characters of forced text looked ahead at once
_LITERAL = re.compile(r'"(?:[^"\\]|\\.)*"')


def forcing_is_exact(gbnf: str) -> bool:
    """True when every character ``gbnf`` can allow is in :data:`ALPHABET`, so probing those characters tells
    forced text exactly: ASCII only, no escapes (``\\x``, ``\\u``), no negated class, no wildcard."""
    outside = _LITERAL.sub('""', gbnf)
    return (gbnf.isascii() and not re.search(r"\\[xuU]", gbnf) and "[^" not in outside
            and "." not in outside)


def character_tokens(llm: Any) -> dict[str, int] | None:
    """For each character of :data:`ALPHABET`, a token of ``llm`` whose text is exactly that character;
    None when the vocabulary lacks one (then nothing is fast-forwarded)."""
    found = {}
    for char in ALPHABET:
        tokens = llm.tokenize(char.encode(), add_bos=False, special=False)
        if len(tokens) != 1 or llm.detokenize(tokens) != char.encode():
            return None
        found[char] = tokens[0]
    return found


def _token_array(api: Any, size: int) -> tuple[np.ndarray, Any]:
    data = np.zeros(size, dtype=np.dtype([("id", np.intc), ("logit", np.single), ("p", np.single)], align=True))
    return data, api.llama_token_data_array(data=data.ctypes.data_as(api.llama_token_data_p), size=size,
                                            selected=-1, sorted=False)


class ConstrainedGreedy:
    """Greedy decoding under a GBNF grammar: the token llama.cpp's grammar-then-greedy chain picks, found by
    asking the grammar about the most likely tokens only.

    The grammar judges the ``SHORTLIST`` most likely tokens; the best one it allows is the most likely allowed
    token of the whole vocabulary, unless it ties with the shortlist's least likely token or none is allowed,
    and only then is the grammar applied to every token. With Gemma's 262k-token vocabulary a full grammar
    pass costs about 40 ms, the shortlist about 1 ms. ``shortlist=False``: always the full pass.

    With ``characters`` (:func:`character_tokens`) and a grammar :func:`forcing_is_exact` accepts,
    :meth:`forced` tells the text the grammar allows no alternative to.
    """

    SHORTLIST = 64

    def __init__(self, api: Any, vocab: Any, n_vocab: int, gbnf: str | None, shortlist: bool = True,
                 characters: dict[str, int] | None = None) -> None:
        self.api, self.n_vocab, self.shortlist = api, n_vocab, shortlist
        self.grammar = (api.llama_sampler_init_grammar(vocab, gbnf.encode("utf-8"), ROOT_RULE.encode("utf-8"))
                        if gbnf is not None else None)
        self._few, self._few_array = _token_array(api, min(self.SHORTLIST, n_vocab))
        self._all: Any = None
        self.characters = characters if gbnf is not None and characters and forcing_is_exact(gbnf) else None
        if self.characters:
            end = api.llama_vocab_eos(vocab)
            self._probe_ids = np.array([*self.characters.values(), end if end >= 0 else api.llama_vocab_eot(vocab)],
                                       dtype=np.intc)
            self._probe, self._probe_array = _token_array(api, len(self._probe_ids))
            self._probe_chars = list(self.characters)

    def pick(self, logits: np.ndarray) -> int:
        """The next token for these logits; the grammar (if any) advances past it."""
        if self.grammar is None:
            return int(np.argmax(logits))
        token = self._best_of_shortlist(logits) if self.shortlist else None
        if token is None:
            token = self._best_allowed(logits)
        self.accept(token)
        return token

    def accept(self, token: int) -> None:
        """Advance the grammar past ``token`` (which it must allow)."""
        if self.grammar is not None:
            self.api.llama_sampler_accept(self.grammar, token)

    def forced(self) -> tuple[str, bool]:
        """(the text the grammar forces next, whether the grammar is then complete with nothing more allowed);
        ("", False) without fast-forwarding.

        Trailing whitespace is left out: tokenizers attach a space to the word after it (" blue"), so the
        model's own next token carries it, as it did in training, instead of a lone space token."""
        if not self.characters:
            return "", False
        text, complete = self._probe_forced()
        kept = text.rstrip(" \t\n\r")
        return kept, complete and kept == text

    def _probe_forced(self) -> tuple[str, bool]:
        probe = self.api.llama_sampler_clone(self.grammar)
        text = ""
        try:
            while len(text) < FORCED_LIMIT:
                self._probe["id"], self._probe["logit"], self._probe["p"] = self._probe_ids, 0.0, 0.0
                self._probe_array.size, self._probe_array.selected = len(self._probe_ids), -1
                self.api.llama_sampler_apply(probe, ctypes.byref(self._probe_array))
                allowed = np.isfinite(self._probe["logit"])
                chars = np.flatnonzero(allowed[:-1])
                if allowed[-1] or len(chars) != 1:  # the answer may end here, or goes on more than one way
                    return text, bool(allowed[-1]) and not len(chars)
                char = self._probe_chars[int(chars[0])]
                text += char
                self.api.llama_sampler_accept(probe, self.characters[char])
        finally:
            self.api.llama_sampler_free(probe)
        return text, False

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
