"""The browser monitor (issue 18): watch and steer a run, replay a recorded one.

``proc.LiveMonitor`` serves the page (FastAPI + uvicorn on 127.0.0.1, a random token, server-
sent events; ``app``) from the run's events.jsonl (``hub``) in a child process;
``probe.RunProbe`` adds measured values and camera frames to that log; ``server.replay`` serves
a finished run; ``commands`` is the command line's side.  Nothing here is imported by a run
without ``--monitor``.
"""
