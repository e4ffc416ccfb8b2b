"""adl-exec: a behaviour-tree task executive with plug-in skills for assistive manipulation."""

__version__ = "0.1.0"
