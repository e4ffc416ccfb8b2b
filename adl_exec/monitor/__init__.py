"""The browser monitor (issue 18): watch and steer a run, replay a recorded one.

``server.Monitor`` serves the page (FastAPI + uvicorn on 127.0.0.1, a random token, server-
sent events) from the run's events.jsonl; ``probe.RunProbe`` adds measured values and camera
frames to that log; ``server.replay`` serves a finished run.  Nothing here is imported by a run
without ``--monitor``.
"""
