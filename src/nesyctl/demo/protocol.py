"""What the page may ask for, checked before anything runs, and the one-line answers to a bad request.

A request to ``POST /api/episodes`` is a JSON object::

    {"instruction": "put the red marker under the blue one", "method": "llm+dl",
     "model": "gemma3-270m-nesy", "seed": 7}

``world`` (optional) is ``relation`` (the paper's two markers, the default), ``scene`` or ``arm``. ``seed`` picks
the start state exactly as ``env.reset(seed=seed)`` draws it (``GET /api/start?seed=7`` shows
it first); ``model`` must be one the server lists (``GET /api/config``), so a page can never name a file or a
server address. Anything else (unknown field or method, wrong type, an instruction longer than
``MAX_INSTRUCTION_CHARS``, a body over ``MAX_BODY_BYTES``, malformed JSON) is refused with a 4xx status and
``{"error": "<one line>"}``.
"""

from __future__ import annotations

import json
import reprlib
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

MAX_INSTRUCTION_CHARS = 300  # the generator's longest instruction is under 150 characters
MAX_BODY_BYTES = 16 * 1024  # a request is a few hundred bytes; the rest of a larger body is read and dropped
MAX_SEED = 2**31 - 1
WORLDS = ("relation", "scene", "arm")
WORLD_CHOICES = "relation (two markers), scene or arm"
METHOD_LABELS = {"llm+dl": "LLM+DL", "llm": "LLM-only", "dl": "DL-only"}  # the page's method picker
EXAMPLE = '{"instruction": "put the red marker under the blue one", "method": "llm+dl", "seed": 0}'


class RequestError(Exception):
    """A request the page must not send: its HTTP status and one line that names the problem and the fix."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status, self.message = status, message


class EpisodeRequest(BaseModel):
    """One episode: the instruction, the method, the model (None: the server's default) and the start's seed."""

    model_config = ConfigDict(extra="forbid", str_strip_whitespace=True, frozen=True)

    instruction: str = Field(min_length=1, max_length=MAX_INSTRUCTION_CHARS)
    method: Literal["llm+dl", "llm", "dl"] = "llm+dl"
    world: Literal["relation", "scene", "arm"] = "relation"  # two markers, a scene of 2-8 objects, or the arm
    model: str | None = Field(default=None, max_length=200)
    seed: int = Field(default=0, ge=0, le=MAX_SEED)

    @classmethod
    def from_body(cls, body: bytes) -> EpisodeRequest:
        """Parse and check a request body; raise :class:`RequestError` with one line when it is bad."""
        try:
            data = json.loads(body)
        except ValueError as error:  # JSONDecodeError, UnicodeDecodeError, or an integer of 5,000 digits
            detail = (error.msg if isinstance(error, json.JSONDecodeError) else
                      "not UTF-8" if isinstance(error, UnicodeDecodeError) else "a number with too many digits")
            raise RequestError(400, f"malformed JSON in the request body ({detail}); send an object like "
                                    f"{EXAMPLE}") from None
        except RecursionError:  # thousands of nested brackets fit in a few KB
            raise RequestError(400, f"the request body nests too deeply to read; send a flat object like "
                                    f"{EXAMPLE}") from None
        if not isinstance(data, dict):
            raise RequestError(400, f"the request body must be a JSON object like {EXAMPLE}")
        try:
            return cls.model_validate(data)
        except ValidationError as error:
            raise RequestError(422, describe(error.errors()[0])) from None
        except RecursionError:
            raise RequestError(400, f"the request body nests too deeply to check; send a flat object like "
                                    f"{EXAMPLE}") from None


def describe(error: dict[str, Any]) -> str:
    """One pydantic error as one line a person can act on."""
    field = ".".join(str(part) for part in error.get("loc", ())) or "body"
    kind, given = error.get("type", ""), error.get("input")
    if kind == "missing":
        return f"missing field {field!r}; send an object like {EXAMPLE}"
    if kind == "extra_forbidden":
        return f"unknown field {field!r}; the fields are {', '.join(EpisodeRequest.model_fields)}"
    if field == "method":
        return f"unknown method {_short(given)}; choose one of {', '.join(METHOD_LABELS)}"
    if field == "world":
        return f"unknown world {_short(given)}; choose {WORLD_CHOICES}"
    if kind == "string_too_long" and isinstance(given, str):
        return (f"{field} is {len(given):,} characters long; at most "
                f"{error.get('ctx', {}).get('max_length')} are read")
    if kind == "string_too_short":
        return f"{field} is empty; type what the red marker should do, e.g. \"put red under blue\""
    return f"{field}: {error.get('msg', 'invalid')} (got {_short(given)})"


_SHORT = reprlib.Repr()  # bounded even for a value nested 900 deep (repr() would recurse)
_SHORT.maxlevel, _SHORT.maxstring, _SHORT.maxother = 2, 60, 60


def _short(value: Any, limit: int = 40) -> str:
    text = _SHORT.repr(value)
    return text if len(text) <= limit else text[:limit] + "..."
