"""``nesyctl demo``: a local page where an instruction moves the red marker, live, step by step.

The page is a thin client: the server owns every episode and runs it with the objects the CLI uses
(``make_env``, ``make_policy``, the env's own ``render()``), one model call at a time on one worker thread,
and streams each step to the page as it is computed (server-sent events). See ``docs/demo.md``.

    >>> from nesyctl.demo import DemoConfig, DemoService, create_app
    >>> app = create_app(DemoService(DemoConfig(model="gemma3-270m-nesy")))   # an ASGI app for uvicorn
"""

from nesyctl.demo.server import DemoConfig, DemoService, create_app

__all__ = ["DemoConfig", "DemoService", "create_app"]
