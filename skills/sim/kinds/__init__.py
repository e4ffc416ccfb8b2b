"""World entity kinds of the pybullet backend, registered in the ``adl_exec.world_kinds``
entry-point group (pyproject.toml): the generic ``robot``, ``camera``, ``primitive``, ``urdf``,
``articulated``, ``food`` and ``user``, and the feeding task's ``table``, ``bowl``, ``spoon``,
``distractor`` and ``bite_scorer``.  Each module holds a kind's schema and a ``KIND``; the
builders import pybullet only when called."""
