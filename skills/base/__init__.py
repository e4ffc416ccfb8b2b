"""The mobile base (a powered wheelchair): where it could stand for a task
(isBasePlacementPossible) and driving it there (moveBase)."""
