"""Primitive plans (``adl-exec run --plan``): a list of primitive calls such as a VLM emits,
parsed by a strict grammar, checked against a vocabulary and symbolically as a whole, then
expanded into a task tree with the usual safety scopes."""
