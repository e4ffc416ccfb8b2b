"""Validate domain, tree and world YAML files into the typed specs of ``adl_exec.spec``.

Every problem is collected (not just the first) with the file:line:col of the offending node,
so an author fixes a file in one pass.  Type flow through the tree (which symbol holds which
value type after each skill output) is checked here, before anything runs.

One job per module: ``checker`` (positioned helpers), ``domain``, ``world``, ``tree`` (nodes),
``includes`` (file references and subtree expansion), ``typeflow`` (port types),
``entries`` (world-model entries the tree's skills read and write), ``task`` (loading a
task and a subtree file).  This module re-exports the public names.
"""

from __future__ import annotations

from adl_exec.schema.checker import IDENT, Checker, show, tname
from adl_exec.schema.domain import (
    action_defaults,
    check_atom,
    check_domain,
    check_skill_call,
    load_domain,
    unknown_skill,
    unknown_skill_hint,
)
from adl_exec.schema.entries import SkillCall, check_entries, skill_calls
from adl_exec.schema.includes import (
    MAX_INCLUDE_DEPTH,
    MAX_INCLUDES,
    expand_include,
    load_ref,
    ref_path,
)
from adl_exec.schema.task import detect_kind, load_subtree, load_task, sub_doc, task_params
from adl_exec.schema.tree import (
    COMPOSITES,
    DECORATORS,
    LEAF_SIBLINGS,
    MAX_TREE_NODES,
    NODE_KINDS,
    SCOPES,
    TreeLoader,
)
from adl_exec.schema.typeflow import TypeFlow, arg_problem
from adl_exec.schema.world import check_world, load_world

# the names this module had before it became a package (adl_exec/planning/loader.py uses one)
_check_atom = check_atom
_check_skill_call = check_skill_call
_show = show
_tname = tname

__all__ = [
    "COMPOSITES", "DECORATORS", "IDENT", "LEAF_SIBLINGS", "MAX_INCLUDES", "MAX_INCLUDE_DEPTH",
    "MAX_TREE_NODES", "NODE_KINDS", "SCOPES", "Checker", "SkillCall", "TreeLoader", "TypeFlow",
    "action_defaults", "arg_problem", "check_atom", "check_domain", "check_entries",
    "check_skill_call", "skill_calls",
    "check_world", "detect_kind", "expand_include", "load_domain", "load_ref", "load_subtree",
    "load_task", "load_world", "ref_path", "show", "sub_doc", "task_params", "tname",
    "unknown_skill", "unknown_skill_hint",
]
