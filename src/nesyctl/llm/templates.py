"""Chat messages to prompt text for in-process models, with the model's own chat template when it has one.

Rendering in our code (rather than llama-cpp-python's chat handler) lets chat requests share the completion
path: the same KV-cache reuse, and ``choices`` scored as the start of the assistant's reply. A model without a
template (Gemma 3 270M is a base model) gets a plain ``Role: text`` transcript ending in ``Assistant:``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

TEMPLATE_KEY = "tokenizer.chat_template"
PLAIN_ROLES = {"system": "System", "user": "User", "assistant": "Assistant"}


@dataclass
class ChatRenderer:
    """Renders a list of ``{"role", "content"}`` messages, ending with the cue for the assistant's turn."""

    template: str | None
    bos_text: str
    eos_text: str
    _formatter: Any = field(default=None, init=False, repr=False)

    @classmethod
    def for_model(cls, llm: Any) -> ChatRenderer:
        """The renderer for a loaded ``llama_cpp.Llama``: its GGUF chat template and special-token texts."""
        model = llm._model
        bos = model.token_get_text(llm.token_bos()) if llm.token_bos() >= 0 else ""
        eos = model.token_get_text(llm.token_eos()) if llm.token_eos() >= 0 else ""
        return cls(template=llm.metadata.get(TEMPLATE_KEY), bos_text=bos, eos_text=eos)

    def render(self, messages: list[dict[str, str]]) -> str:
        if not messages:
            raise ValueError("a chat request needs at least one message")
        if self.template is None:
            lines = [f"{PLAIN_ROLES.get(m['role'], m['role'].title())}: {m['content']}" for m in messages]
            return "\n".join(lines) + f"\n{PLAIN_ROLES['assistant']}:"
        if self._formatter is None:  # compiling the Jinja template once per model
            from llama_cpp.llama_chat_format import Jinja2ChatFormatter

            self._formatter = Jinja2ChatFormatter(template=self.template, eos_token=self.eos_text,
                                                  bos_token=self.bos_text)
        return self._formatter(messages=messages).prompt
