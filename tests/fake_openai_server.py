"""A FAKE OpenAI-compatible server that misbehaves on purpose, for the failure paths no real server shows on
demand. The requested ``model`` name picks the behaviour:

* ``junk-text``   - a well-formed answer whose text is junk;
* ``empty-text``  - a well-formed answer with empty text;
* ``cut-text``    - a well-formed answer whose JSON text is cut off (``finish_reason="length"``);
* ``no-choices``  - a well-formed answer with an empty ``choices`` list;
* ``html-body``   - HTTP 200 with an HTML page instead of JSON;
* ``bad-json``    - HTTP 200 that says JSON and sends broken JSON;
* ``cut-body``    - HTTP 200 that announces more bytes than it sends, then closes;
* ``http-500``    - HTTP 500;
* ``slow``        - answers correctly after ``SLOW_SECONDS`` (past the client's timeout in the tests).

Real behaviour (structured output, logprobs) is tested against the real llama-cpp-python server.
"""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

SLOW_SECONDS = 3.0
JUNK_TEXT = "Sure! The red thing goes... \x00\ufffd}}{{"
CUT_TEXT = '{"relation": "lef'


def _completion(text: str, chat: bool, finish_reason: str = "stop") -> dict[str, Any]:
    choice: dict[str, Any] = {"index": 0, "finish_reason": finish_reason, "logprobs": None}
    if chat:
        choice["message"] = {"role": "assistant", "content": text}
    else:
        choice["text"] = text
    return {"id": "fake-1", "object": "chat.completion" if chat else "text_completion", "created": 0,
            "model": "fake", "choices": [choice],
            "usage": {"prompt_tokens": 3, "completion_tokens": 1, "total_tokens": 4}}


class _Handler(BaseHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:  # keep test output clean
        pass

    def _send(self, status: int, body: bytes, content_type: str = "application/json",
              length: int | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body) if length is None else length))
        self.end_headers()
        try:
            self.wfile.write(body)
            self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError):  # the client gave up first (the timeout tests)
            self.close_connection = True

    def do_GET(self) -> None:
        self._send(200, json.dumps({"object": "list", "data": [{"id": "fake", "object": "model"}]}).encode())

    def do_POST(self) -> None:
        length = int(self.headers.get("Content-Length", "0"))
        request = json.loads(self.rfile.read(length) or b"{}")
        chat = self.path.endswith("/chat/completions")
        model = request.get("model", "")
        if model == "slow":
            time.sleep(SLOW_SECONDS)
        if model == "http-500":
            self._send(500, b'{"error": {"message": "fake internal error"}}')
        elif model == "html-body":
            self._send(200, b"<html><body>502 Bad Gateway</body></html>", content_type="text/html")
        elif model == "bad-json":
            self._send(200, b'{"choices": [{"text": "left_of", ')
        elif model == "cut-body":
            body = json.dumps(_completion("left_of", chat)).encode()
            self._send(200, body[: len(body) // 2], length=len(body))
            self.close_connection = True
        elif model == "no-choices":
            answer = _completion("", chat)
            answer["choices"] = []
            self._send(200, json.dumps(answer).encode())
        else:
            text, finish = {"junk-text": (JUNK_TEXT, "stop"), "empty-text": ("", "stop"),
                            "cut-text": (CUT_TEXT, "length")}.get(model, ('{"relation": "left_of"}', "stop"))
            self._send(200, json.dumps(_completion(text, chat, finish)).encode())


class FakeOpenAIServer:
    """Runs the fake on a free loopback port in a daemon thread: ``with FakeOpenAIServer() as url: ...``."""

    def __init__(self) -> None:
        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"

    def __enter__(self) -> str:
        self.thread.start()
        return self.base_url

    def __exit__(self, *exc_info: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
