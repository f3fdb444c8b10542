"""GBNF grammars built in code, so that every grammar we hand to llama.cpp has been through tested builders.

llama.cpp parses a grammar only when a sampler is made, and an invalid grammar crashes the process instead of
raising; :func:`nesyctl.llm.llamacpp.LlamaCppBackend` therefore also checks any caller-supplied grammar before
sampling. JSON schemas are converted with llama-cpp-python's own converter (it drops ``minimum``/``maximum``,
so numeric ranges are still the caller's to validate).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

from nesyctl.errors import ConfigError

ROOT_RULE = "root"

_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\r": "\\r", "\t": "\\t"}


def gbnf_literal(text: str) -> str:
    """``text`` as a quoted GBNF string literal (backslash, quote and control characters escaped)."""
    escaped = "".join(_ESCAPES.get(char, char) if ord(char) >= 0x20 or char in _ESCAPES
                      else f"\\x{ord(char):02x}" for char in text)
    return f'"{escaped}"'


def choice_gbnf(choices: Sequence[str]) -> str:
    """A grammar whose only sentences are the given strings: ``root ::= "a" | "b" | ...``."""
    if not choices or any(not choice for choice in choices):
        raise ValueError("choice_gbnf needs at least one non-empty choice")
    return f"{ROOT_RULE} ::= " + " | ".join(gbnf_literal(choice) for choice in choices) + "\n"


@lru_cache(maxsize=64)
def _schema_gbnf_cached(schema_json: str) -> str:
    try:
        from llama_cpp.llama_grammar import json_schema_to_gbnf
    except ImportError as error:  # the converter ships with llama-cpp-python
        raise ConfigError("converting a JSON schema to a grammar needs llama-cpp-python: "
                          "pip install 'llama-cpp-python[server]'") from error
    try:
        return json_schema_to_gbnf(schema_json)
    except (ValueError, KeyError, TypeError, NotImplementedError) as error:
        raise ConfigError(f"cannot turn this JSON schema into a grammar: {error}") from None


def schema_gbnf(schema: dict[str, Any]) -> str:
    """A GBNF grammar accepting exactly the JSON documents of ``schema`` (cached by the schema's JSON)."""
    return _schema_gbnf_cached(json.dumps(schema, sort_keys=True))
