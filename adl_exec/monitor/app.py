"""The monitor's web app (FastAPI): the page, its script, the event stream and the buttons.

Every route needs the token (``?token=`` or the ``X-Token`` header), compared in constant
time; without it the answer is 403.  Routes:

* ``GET /`` the page; ``GET /static/{file}`` its script and style (served from the package:
  the page works offline);
* ``GET /api/info`` mode (live or replay), the run folders;
* ``GET /api/events?since=N`` every record from ``seq`` N (JSON), ``GET /api/stream?since=N``
  the same, then live, as server-sent events (one ``data:`` line per record);
* ``GET /api/file/{run}/{path}`` a picture of a run folder (``monitor/*.jpg``,
  ``snapshot_*.png``), nothing else;
* ``POST /api/control/{command}`` stop, pause, resume: the same ``Controls`` commands as
  ``serve`` (a replay answers 409).
"""

from __future__ import annotations

import asyncio
import json
import re
import secrets
from collections.abc import AsyncIterator, Callable
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import Depends, FastAPI, HTTPException, Request
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from sse_starlette.sse import EventSourceResponse

from adl_exec.controls import CONTROL_COMMANDS
from adl_exec.monitor.hub import EventHub

STATIC = ("monitor.js", "monitor.css")
PICTURE = re.compile(r"^(monitor/f\d{4}_(rgb|depth)\.jpg|snapshot_(start|end)\.png)$")
KEEPALIVE_S = 15.0


def _static(name: str) -> bytes:
    return resources.files("adl_exec.monitor").joinpath("static", name).read_bytes()


def make_app(hub: EventHub, token: str, control: Callable[[str], dict[str, Any]] | None,
             mode: str = "live") -> FastAPI:
    """The app for one hub; ``control(command)`` carries the buttons (None: a replay)."""
    app = FastAPI(title="adl-exec monitor", docs_url=None, redoc_url=None, openapi_url=None)

    def check(request: Request) -> None:
        given = request.query_params.get("token") or request.headers.get("x-token") or ""
        if not secrets.compare_digest(given.encode(), token.encode()):
            raise HTTPException(status_code=403, detail="a valid token is required")

    auth = [Depends(check)]

    @app.get("/", dependencies=auth, response_class=HTMLResponse)
    def page() -> HTMLResponse:
        return HTMLResponse(_static("index.html").decode(),
                            headers={"Cache-Control": "no-store",
                                     "Referrer-Policy": "no-referrer"})

    @app.get("/static/{name}", dependencies=auth)
    def static(name: str) -> Response:
        if name not in STATIC:
            raise HTTPException(status_code=404)
        kind = "text/javascript" if name.endswith(".js") else "text/css"
        return Response(_static(name), media_type=kind)

    @app.get("/api/info", dependencies=auth)
    def info() -> dict[str, Any]:
        return {"mode": mode, "runs": [str(r) for r in hub.runs], "events": len(hub.events),
                "controls": list(CONTROL_COMMANDS) if control is not None else []}

    @app.get("/api/events", dependencies=auth)
    def events(since: int = 0) -> JSONResponse:
        return JSONResponse(hub.since(since))

    @app.get("/api/stream", dependencies=auth)
    async def stream(request: Request, since: int = 0) -> EventSourceResponse:
        async def gen() -> AsyncIterator[dict[str, str]]:
            sub = hub.subscribe()
            sent = since
            try:
                while not await request.is_disconnected():
                    sub[1].clear()
                    batch = hub.since(sent)
                    for rec in batch:
                        yield {"data": json.dumps(rec, default=str)}
                    sent += len(batch)
                    if not batch:
                        try:
                            await asyncio.wait_for(sub[1].wait(), KEEPALIVE_S)
                        except TimeoutError:
                            yield {"comment": "keep-alive"}
            finally:
                hub.unsubscribe(sub)
        return EventSourceResponse(gen(), headers={"Cache-Control": "no-store"})

    @app.get("/api/file/{run}/{path:path}", dependencies=auth)
    def picture(run: int, path: str) -> FileResponse:
        if not (0 <= run < len(hub.runs)) or not PICTURE.match(path):
            raise HTTPException(status_code=404)
        f = Path(hub.runs[run]) / path
        if not f.is_file():
            raise HTTPException(status_code=404)
        return FileResponse(f)

    @app.post("/api/control/{command}", dependencies=auth)
    def command(command: str) -> dict[str, Any]:
        if control is None:
            raise HTTPException(status_code=409, detail="a replay has no controls")
        if command not in CONTROL_COMMANDS:
            raise HTTPException(status_code=404, detail=f"unknown command {command!r}")
        return control(command)

    return app
