"""Language-model backends (paper Sec. 3.3): one interface, in-process llama.cpp and OpenAI-compatible HTTP.

>>> from nesyctl.llm import Request, get_backend
>>> backend = get_backend("smollm2")                       # or "gguf:PATH", "ollama:mistral", ...
>>> backend.execute(Request(prompt="...", choices=("left_of", "right_of"))).choice_logprobs
"""

from nesyctl.llm.base import Backend, Options, Request, Response
from nesyctl.llm.registry import (
    DEFAULT_MODEL,
    ModelInfo,
    UnknownModelError,
    check_spec,
    get_backend,
    get_task_backend,
    list_models,
)

__all__ = ["DEFAULT_MODEL", "Backend", "ModelInfo", "Options", "Request", "Response", "UnknownModelError",
           "check_spec", "get_backend", "get_task_backend", "list_models"]
