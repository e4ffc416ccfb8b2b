"""Imported once by the campaign's fork server (adl_exec/campaign_fork.py): every module an
``adl-exec run`` imports (the executive, the plug-ins of every ``adl_exec.*`` entry-point group,
the world kinds' builders), so a trial forked from the server starts without ~2-3 s of imports.

Only imports: nothing is run, no simulator is connected, no thread is started.  A plug-in that
fails to import here is left alone; the trial imports it again and reports it as a fresh
process would.
"""

from __future__ import annotations

from importlib.metadata import entry_points

import adl_exec.cli  # noqa: F401
import adl_exec.runner  # noqa: F401


def _load_plugins() -> int:
    loaded = 0
    for group in sorted(g for g in entry_points().groups if g.startswith("adl_exec.")):
        for ep in entry_points(group=group):
            try:
                obj = ep.load()
                builder = getattr(obj, "builder", None)   # a world kind: import its builder
                if callable(builder):
                    builder()
                loaded += 1
            except Exception:  # noqa: BLE001 - the trial meets the failure itself
                continue
    return loaded


PLUGINS_LOADED = _load_plugins()
