"""OpenAI-compatible servers as configuration: where each listens and how it takes structured output.

The servers differ in what they honour (see FACTS.md): llama.cpp's ``llama-server`` takes a standard
``json_schema`` response format, llama-cpp-python's server answers that with HTTP 500 and wants
``json_object`` plus ``schema`` (or a GBNF ``grammar``), vLLM takes ``structured_outputs`` in the body,
Ollama wants its sampling options and ``keep_alive`` (or it unloads the model after 5 minutes).
Adding a server is adding a :class:`Preset` here, not a class.
"""

from __future__ import annotations

import urllib.parse
from dataclasses import dataclass, field
from typing import Any, Literal

from nesyctl.errors import ConfigError

# How a JSON schema is sent on the chat endpoint.
ChatSchemaStyle = Literal["json_schema", "json_object"]
# How a JSON schema is sent on the completions endpoint (which has no standard field for it).
CompletionSchemaStyle = Literal["response_format", "json_schema_field", "grammar", "structured_outputs"]
# How a choice among fixed strings is enforced while scoring.
ChoiceStyle = Literal["grammar", "structured_outputs", "none"]


@dataclass(frozen=True)
class Preset:
    """One kind of OpenAI-compatible server."""

    name: str  # the spec prefix, as in "ollama:mistral"
    display: str  # the server's name in messages
    default_base_url: str | None  # None: the spec carries the address ("openai:BASE_URL#MODEL")
    start_hint: str  # how a user starts the server, quoted in "cannot reach" errors
    chat_schema: ChatSchemaStyle = "json_schema"
    completion_schema: CompletionSchemaStyle = "response_format"
    accepts_grammar: bool = False  # takes extra_body={"grammar": GBNF}
    choice_constraint: ChoiceStyle = "none"
    returns_logprobs: bool = False  # answers logprobs/top_logprobs, so choices can be scored
    env_var: str | None = None  # an environment variable that overrides the address
    extra_body: dict[str, Any] = field(default_factory=dict)  # sent with every request
    example: str = ""


OLLAMA_KEEP_ALIVE = "30m"  # Ollama unloads a model after 5 idle minutes by default; first calls are then slow
OLLAMA_NUM_CTX = 4096

PRESETS: dict[str, Preset] = {preset.name: preset for preset in (
    Preset(
        name="ollama", display="Ollama", default_base_url="http://127.0.0.1:11434/v1", env_var="OLLAMA_HOST",
        start_hint="start it with `ollama serve` (and `ollama pull NAME`)",
        # /v1 ignores `options`; they are honoured by newer servers and harmless otherwise. For a larger
        # context set OLLAMA_CONTEXT_LENGTH where the server runs.
        extra_body={"keep_alive": OLLAMA_KEEP_ALIVE, "options": {"num_ctx": OLLAMA_NUM_CTX}},
        example="ollama:mistral"),
    Preset(
        name="llama-server", display="llama.cpp llama-server", default_base_url="http://127.0.0.1:8080/v1",
        start_hint="start it with `llama-server -m MODEL.gguf --port 8080`",
        completion_schema="json_schema_field", accepts_grammar=True, choice_constraint="grammar",
        returns_logprobs=True, example="llama-server:default"),
    Preset(
        name="vllm", display="vLLM", default_base_url="http://127.0.0.1:8000/v1",
        start_hint="start it with `vllm serve MODEL`",
        completion_schema="structured_outputs", choice_constraint="structured_outputs", returns_logprobs=True,
        example="vllm:meta-llama/Llama-3.2-3B-Instruct"),
    Preset(
        name="lmstudio", display="LM Studio", default_base_url="http://127.0.0.1:1234/v1",
        start_hint="start LM Studio's local server (`lms server start`) and load the model",
        example="lmstudio:mistral-7b-instruct"),
    Preset(
        name="llama-cpp-python", display="llama-cpp-python server", default_base_url="http://127.0.0.1:8000/v1",
        start_hint="start it with `python -m llama_cpp.server --model MODEL.gguf`",
        chat_schema="json_object", completion_schema="grammar", accepts_grammar=True,
        choice_constraint="grammar", returns_logprobs=True, example="llama-cpp-python:smollm2"),
    Preset(
        name="openai", display="OpenAI-compatible server", default_base_url=None,
        start_hint="check the address, or start the server",
        returns_logprobs=True, example="openai:http://127.0.0.1:8080/v1#MODEL"),
)}


def normalize_base_url(address: str, default_port: int | None = None) -> str:
    """``host[:port]`` or ``http://host:port[/v1]`` (as OLLAMA_HOST is written) to ``http://host:port/v1``."""
    address = address.strip().rstrip("/")
    if "://" in address:
        default_port = None  # a full URL says its port (or its scheme's)
    else:
        address = f"http://{address}"
    scheme, _, rest = address.partition("://")
    host, slash, path = rest.partition("/")
    if host.startswith("0.0.0.0"):  # a bind-all address is where a server listens, not where to connect
        host = "127.0.0.1" + host[len("0.0.0.0"):]
    if default_port is not None and ":" not in host:
        host = f"{host}:{default_port}"
    address = f"{scheme}://{host}{slash}{path}"
    address = address if address.endswith("/v1") else f"{address}/v1"
    _check_address(address)
    return address


def _check_address(address: str) -> None:
    """A server address must be http(s)://HOST[:PORT]/...; a bad one is a ConfigError, not InvalidURL later."""
    parts = urllib.parse.urlsplit(address)
    try:
        port = parts.port  # raises ValueError for a non-numeric or out-of-range port
    except ValueError:
        port = -1
    if parts.scheme not in ("http", "https") or not parts.hostname or port == -1:
        raise ConfigError(f"bad server address {address!r}: expected http://HOST:PORT (a port of 1-65535), "
                          "e.g. http://127.0.0.1:11434")
