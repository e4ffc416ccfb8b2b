"""Skill plug-ins of the affordance memory: ``retrieveAffordance(task, out affordance)`` and
``affordancePart(affordance, out part)``.

retrieveAffordance does the seed's whole pipeline on one depth frame: the object's mask from
the depth (skills/affordance/segment.py, bounded by the faces the part detector sees), its
crop; the demonstration retrieved for the task by language, image and IMD
(skills/affordance/retrieval.py); its contact and post-contact path carried onto it by
the objects' fronts in depth (front_frame.py: its place on the front in half-sizes, its
height off it, the direction's components), or -- for a record without depth, or with
``transfer: dense`` -- by dense correspondence and a RANSAC line (transfer.py), lifted with the
depth and the clustered surface normals (lifting.py).

affordancePart turns the affordance into the part to grasp and move: the perceived part whose
handle is nearest the transferred contact, with the demonstration's joint (part.py) -- what
grasp and followAffordance then use.  How far to open is the task's (the tree's): a
demonstration's opening in metres belongs to its own object's size.

The memory folder is the tuning's ``memory`` (``--memory DIR`` on the command line), else the
project's ``memory/``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from adl_exec.skill import Param, Skill, SkillResult
from adl_exec.skillparams import params_for
from skills.affordance.affordance import Affordance
from skills.affordance.demo import Demonstration
from skills.affordance.front_frame import FrontFrame, carry, front_frame, leaving_direction
from skills.affordance.image import ObjectImage, crop, project
from skills.affordance.memory import Memory, default_memory_dir
from skills.affordance.part import nearest_part, with_affordance_joint
from skills.affordance.pick_record import cylinder_mask
from skills.affordance.retrieval import FeatureCache, NoTaskMatch, retrieve
from skills.affordance.segment import object_mask
from skills.affordance.transfer import transfer
from skills.perception.articulated import PartDetectParams, detect_parts, select_part
from skills.perception.articulated_sense import as_seen_moving, seen_moving_text

MODES = ("pipeline", "semantic", "random")
TRANSFERS = ("front", "dense")


@dataclass(frozen=True)
class AffordanceParams:
    """retrieveAffordance's tuning (``skill_params: {retrieveAffordance: {...}}``)."""

    memory: str = ""            # the memory folder ("" = the project's memory/)
    k: int = 5                  # demonstrations kept by the semantic stage
    mode: str = "pipeline"      # pipeline | semantic (no geometric stage) | random (baseline)
    imd_rank: str = "sum"       # sum (the seed's eq. 3) or mean
    transfer: str = "front"     # front (depth: the objects' fronts, front_frame.py) | dense
    seed: int = 0               # the random baseline's draws (plus the run's seed)


@dataclass(frozen=True)
class AffordancePartParams:
    """affordancePart's tuning."""

    max_contact_m: float = 0.10     # a handle farther from the contact is not the one meant
    max_axis_deg: float = 30.0      # a lifted drawer axis farther off its face normal: bad


@lru_cache(maxsize=4)
def loaded_memory(folder: str) -> tuple[Memory, FeatureCache, dict[str, FrontFrame | None]]:
    """The memory at ``folder``, its feature cache and its demos' fronts, loaded once per
    process (for every skill that reads it)."""
    return Memory(folder), FeatureCache(), {}


def memory_folder(p: AffordanceParams) -> Path:
    return Path(p.memory).expanduser().resolve() if p.memory else default_memory_dir()


class RetrieveAffordance(Skill):
    """Skill plug-in: retrieve a demonstration for the task and transfer its affordance."""

    name = "retrieveAffordance"
    description = ("Retrieve the demonstration of the task most like what the camera sees "
                   "(language, image, IMD), transfer its contact and post-contact direction "
                   "and lift them to 3D.")
    params: ClassVar[tuple[Param, ...]] = (
        Param("task", "str", "in", "the task text, e.g. 'open the drawer'"),
        Param("affordance", "Affordance", "out", "contact, direction, motion model"))
    tuning: ClassVar[type | None] = AffordanceParams

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(AffordanceParams, self.ctx, "retrieveAffordance")   # one tuning for both
        if p.mode not in MODES or p.transfer not in TRANSFERS:
            return SkillResult.failure(f"retrieveAffordance mode {p.mode!r} / transfer "
                                       f"{p.transfer!r}: expected one of {MODES} / "
                                       f"{TRANSFERS}")
        task = str(inputs["task"])
        folder = memory_folder(p)
        memory, cache, fronts = loaded_memory(str(folder))
        if not memory.demos:
            return SkillResult.failure(f"the affordance memory {folder} holds no records"
                                       + (f" ({len(memory.broken)} unreadable)"
                                          if memory.broken else ""))
        t0 = time.perf_counter()
        camera, model = self.ctx.camera, self.ctx.model
        assert camera is not None and model is not None, "retrieveAffordance needs a camera"
        frame = camera.capture()
        T_world_base = np.asarray(model.T_world_base, float)
        try:
            obs = crop(frame, self.mask(frame, T_world_base, inputs))
        except ValueError as exc:
            return SkillResult.failure(f"no object to transfer onto: {exc}")
        t_seg = time.perf_counter()
        rng = np.random.default_rng([p.seed, self.ctx.seed])
        try:
            r = retrieve(task, obs, memory.demos, k=p.k, geometric=p.mode != "semantic",
                         mode="random" if p.mode == "random" else "pipeline", rng=rng,
                         cache=cache, imd_rank=p.imd_rank)
        except NoTaskMatch as exc:
            return SkillResult.failure(f"no demonstration in {folder} matches {task!r}: {exc}")
        demo = memory.demos[r.index]
        t_ret = time.perf_counter()
        try:
            if demo.id not in fronts:
                fronts[demo.id] = _demo_front(demo)
            moved = _front_transfer(demo, fronts[demo.id], obs) if p.transfer == "front" \
                else None
            how = "front"
            if moved is None:      # no depth (a custom record), no front: 2D correspondence
                moved, how = _dense_transfer(demo, obs, cache), "dense"
        except ValueError as exc:
            return SkillResult.failure(f"the demonstration {demo.id} did not transfer: {exc}")
        contact_world, direction_world, normal_world, contact_px, direction_px, extra = moved
        t_end = time.perf_counter()
        aff = Affordance(
            contact_world=contact_world, direction_world=direction_world,
            normal_world=normal_world, contact_px=contact_px + np.asarray(obs.origin_px),
            direction_px=direction_px, demo_id=demo.id, task=demo.task,
            category=demo.category, joint=str(demo.motion.get("joint", "free")),
            hinge=_hinge(demo), amount=float(demo.motion.get("amount", 0.0)),
            scores={"mode": r.mode, "matcher": r.matcher, "candidates": len(r.task_survivors),
                    "semantic": round(r.semantic_scores.get(r.index, float("nan")), 4),
                    "imd_sum": round(r.imd_sum.get(r.index, float("nan")), 3),
                    "transfer": how, **extra,
                    "segment_ms": round(1e3 * (t_seg - t0), 1),
                    "retrieve_ms": round(1e3 * (t_ret - t_seg), 1),
                    "transfer_ms": round(1e3 * (t_end - t_ret), 1)})
        res = SkillResult.success(
            f"{demo.id} ({r.mode}, of {len(r.task_survivors)} for the task): contact "
            f"{np.round(aff.contact_world, 3).tolist()}, direction "
            f"{np.round(aff.direction_world, 2).tolist()}, {aff.joint}", affordance=aff)
        res.info = {"affordance": aff.to_log(), "timings_ms": {k: round(v, 1) for k, v in
                                                              r.timings_ms.items()}}
        return res

    def mask(self, frame: Any, T_world_base: np.ndarray, inputs: dict[str, Any]) -> np.ndarray:
        """The object's pixels: the object of the articulated part the detector sees best
        (segment.py), else the largest object ahead."""
        parts = detect_parts(frame, T_world_base[:3, 3],
                             params_for(PartDetectParams, self.ctx, "detect_part"))
        part = None if isinstance(parts, str) else select_part(parts, "any", T_world_base)
        return object_mask(frame, T_world_base, part=part)


class RetrieveObjectAffordance(RetrieveAffordance):
    """Skill plug-in: retrieveAffordance for a perceived free object (a mug on a table): its
    image is the object's own pixels (the depth points in its fitted cylinder), not the
    largest thing ahead, which is the table it stands on."""

    name = "retrieveObjectAffordance"
    description = ("Retrieve the demonstration of the task most like the perceived object "
                   "(its own pixels), transfer its contact and lift it to 3D.")
    params: ClassVar[tuple[Param, ...]] = (
        Param("task", "str", "in", "the task text, e.g. 'pick up the mug'"),
        Param("obj", "CylinderEstimate", "in", "the perceived object"),
        Param("affordance", "Affordance", "out", "contact, direction, motion model"))
    tuning: ClassVar[type | None] = None    # retrieveAffordance's (skill_params, --memory)

    def mask(self, frame: Any, T_world_base: np.ndarray, inputs: dict[str, Any]) -> np.ndarray:
        obj = inputs["obj"]
        return cylinder_mask(frame, np.asarray(obj.base, float), float(obj.radius),
                             float(obj.height))


Moved = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]


def _demo_path_world(demo: Demonstration) -> np.ndarray | None:
    if demo.T_world_obj is None or demo.trajectory_obj is None:
        return None
    T = np.asarray(demo.T_world_obj, float)
    return np.asarray(demo.trajectory_obj, float) @ T[:3, :3].T + T[:3, 3]


def _demo_front(demo: Demonstration) -> FrontFrame | None:
    if demo.image.depth is None or _demo_path_world(demo) is None:
        return None
    return front_frame(demo.image)


def _front_transfer(demo: Demonstration, front_demo: FrontFrame | None,
                    obs: ObjectImage) -> Moved | None:
    """Contact and leaving direction carried from the demo's front to the observation's
    (front_frame.py); None when either has no front or the demo's path does not move."""
    path = _demo_path_world(demo)
    if front_demo is None or path is None:
        return None
    front_obs = front_frame(obs)
    d_demo = leaving_direction(path)
    if front_obs is None or d_demo is None:
        return None
    moved = carry(front_demo, demo.image, path[0], d_demo, front_obs, obs)
    contact, direction = moved.contact_world, moved.direction_world
    uv = project(obs, np.vstack([contact, contact + 0.05 * direction]))
    d_px = uv[1] - uv[0]
    d_px = d_px / max(float(np.linalg.norm(d_px)), 1e-9)
    return contact, direction, front_obs.n, uv[0], d_px, {
        "reflected": moved.reflected, "shape_mismatch": round(moved.shape_mismatch, 3),
        "searched_m": round(moved.searched_m, 3),
        "front_half_m": [round(x, 3) for x in front_obs.half],
        "demo_front_half_m": [round(x, 3) for x in front_demo.half]}


def _dense_transfer(demo: Demonstration, obs: ObjectImage, cache: FeatureCache) -> Moved:
    """Contact and direction by dense correspondence on the crops, lifted with the depth."""
    from skills.affordance.lifting import lift
    tr = transfer(cache.get(demo.image), cache.get(obs, fine=True), demo.contact_px,
                  demo.trajectory_px, demo.direction_px)
    lifted = lift(obs, tr.contact.px, tr.direction_px)
    return lifted.contact_world, lifted.direction_world, lifted.normal_world, tr.contact.px, \
        tr.direction_px, {"contact_confidence": round(tr.contact.confidence, 3),
                          "direction_source": tr.direction_source,
                          "image_agreement": round(lifted.image_agreement, 3)}


def _hinge(demo: Any) -> str:
    """Where the demonstration's hinge was relative to its contact: 'far' (across the face's
    centre from the contact, the object frame's origin) or 'near'; '' when not revolute."""
    hinge = demo.motion.get("hinge_obj")
    if demo.motion.get("joint") != "revolute" or hinge is None or demo.contact_obj is None:
        return ""
    hinge_y, contact_y = float(hinge[1]), float(np.asarray(demo.contact_obj)[1])
    return "far" if hinge_y * contact_y < 0 else "near"


class AffordancePart(Skill):
    """Skill plug-in: the part an affordance points at, with the demonstration's joint."""

    name = "affordancePart"
    description = ("The articulated part whose handle is nearest the transferred contact, "
                   "with the demonstration's joint.")
    params = (Param("affordance", "Affordance", "in", "the transferred affordance"),
              Param("part", "PartEstimate", "out", "the part to grasp and move"))
    tuning: ClassVar[type] = AffordancePartParams
    reads_optional = ("part",)      # the part as a motion of it has shown it

    def start(self, inputs: dict[str, Any]) -> SkillResult:
        p = params_for(AffordancePartParams, self.ctx, self.name)
        aff: Affordance = inputs["affordance"]
        if aff.joint not in ("prismatic", "revolute"):
            return SkillResult.failure(f"the demonstration {aff.demo_id} moves no joint "
                                       f"({aff.joint or 'none'}): not an articulated part's")
        camera, model = self.ctx.camera, self.ctx.model
        assert camera is not None and model is not None, "affordancePart needs a camera"
        frame = camera.capture()
        base = np.asarray(model.T_world_base[:3, 3], float)
        seen = as_seen_moving(frame, self.world.get("part"))
        if seen is not None:    # what an earlier attempt's motion showed outranks the demo
            return SkillResult.success(seen_moving_text(seen), part=seen)
        parts = detect_parts(frame, base, params_for(PartDetectParams, self.ctx, "detect_part"))
        if isinstance(parts, str):
            return SkillResult.failure(parts)
        near = nearest_part(parts, aff.contact_world, p.max_contact_m)
        if isinstance(near, str):
            return SkillResult.failure(near)
        part, note = with_affordance_joint(near, aff, p.max_axis_deg)
        gap = float(np.linalg.norm(np.asarray(part.handle_now()[0]) - aff.contact_world))
        res = SkillResult.success(f"{part.handle_kind} {gap * 100:.1f} cm from the contact; "
                                  f"{note} (the demonstration moved it "
                                  f"{aff.amount:g} {'m' if aff.joint == 'prismatic' else 'deg'})",
                                  part=part)
        res.info = {"part": part.to_log(), "contact_gap_m": round(gap, 4), "seen": len(parts)}
        return res
