"""The feeding world's simulated things: a physical bowl of food, a spoon, distractors, the user.

Simulator side only.  Skills never read anything here; ``FeedingScene.measure`` (the
evaluator) does, to score each bite:

* the bowl is a static concave mesh, so food pieces rest in it and pour out of it;
* food is many small rigid spheres, free bodies that touch the spoon only through contacts
  (no constraint ever attaches them to it);
* the spoon is a two-link URDF: ``tip`` (the scoop, a shallow tray whose rim really holds food,
  plus the first centimetres of the neck) and ``handle`` (a round rod, what the gripper holds);
* the user is a seated person: torso, neck and head, with a lips patch (a colour the camera can
  see) and a mouth region in front of the lips.  The simulated user takes the bite -- eats the
  pieces inside the mouth region -- once the spoon has rested there ``bite_delay_s``, and then
  says "done" after ``done_delay_s`` (``FeedingScene.user_commands``).

Spoon frame: origin at the scoop's centre on its floor, x from the scoop toward the handle's
free end, z the scoop's normal (up when level).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from skills.sim.objects import (
    BOWL_COLOURS,
    ROD_COLOURS,
    AssetDir,
    add_rod,
    add_table,
    bowl_mesh,
    rot_to_quat,
    write_obj,
)
from skills.spoon_model import (
    HANDLE_RISE,
    NECK_LEN,
    SCOOP_LEN,
    SCOOP_PLATE,
    SCOOP_RIM,
    SCOOP_W,
    SCOOP_WALL,
    end_offset,
)

FOOD_COLOUR = (0.95, 0.62, 0.12, 1.0)      # diced carrot / cereal: distinct from bowl and spoon
LIPS_COLOUR = (0.80, 0.12, 0.18, 1.0)
SKIN_COLOUR = (0.90, 0.72, 0.60, 1.0)
SHIRT_COLOUR = (0.25, 0.40, 0.55, 1.0)
FOOD_SPREAD = 0.6  # of the rim radius: the food is dropped in a column this wide, a mound
FRONT_LIP = 0.3    # the scoop's front lip, a fraction of the rim: low, so food rides on
SPOON_COLOURS = [(0.15, 0.30, 0.80, 1), (0.45, 0.45, 0.50, 1), (0.10, 0.55, 0.20, 1),
                 (0.55, 0.20, 0.60, 1)]   # none food-coloured



# ---------------------------------------------------------------------------------- sampling
def _draw(rng: np.random.Generator, spec: Any) -> float:
    """A number, or ``{nominal, range}`` drawn uniformly within nominal +- range."""
    if isinstance(spec, dict):
        return float(spec["nominal"]) + float(rng.uniform(-1.0, 1.0)) * float(spec.get("range", 0))
    return float(spec)


@dataclass
class FeedingSpec:
    """One seeded draw of the feeding world (all positions in the world frame)."""

    table_centre: np.ndarray
    table_size: tuple[float, float]
    table_height: float
    bowl_centre: np.ndarray         # base centre, on the table top
    bowl_radius: float
    bowl_height: float
    bowl_colour: tuple
    food_count: int
    food_radius: float
    food_mass: float
    spoon_azimuth: float            # rad: direction from the bowl centre to the handle's end
    spoon_handle_length: float
    spoon_handle_radius: float
    spoon_colour: tuple
    head_centre: np.ndarray
    face_yaw: float                 # rad: direction the face looks at (horizontal)
    head_radius: float
    mouth_region: dict
    bite_delay_s: float
    done_delay_s: float
    says_done: bool
    distractors: list[dict] = field(default_factory=list)


def sample_feeding_spec(cfg: dict, rng: np.random.Generator) -> FeedingSpec:
    """Draw the bowl, spoon, distractor and head poses from the world's ranges."""
    table = cfg.get("table", {})
    t_centre = np.array(table.get("centre", [0.65, 0.0]), float)
    t_size = tuple(float(v) for v in table.get("size", [0.8, 1.2]))
    t_h = float(table.get("height", 0.72))
    bowl = cfg["bowl"]
    b_centre = np.array([_draw(rng, bowl["x"]), _draw(rng, bowl["y"]), t_h])
    food = cfg.get("food", {})
    spoon = cfg.get("spoon", {})
    user = cfg["user"]
    head = np.array([_draw(rng, user["head_x"]), _draw(rng, user["head_y"]),
                     _draw(rng, user["mouth_height"]) + float(user.get("mouth_below_centre",
                                                                       0.035))])
    spec = FeedingSpec(
        table_centre=t_centre, table_size=t_size, table_height=t_h, bowl_centre=b_centre,
        bowl_radius=_draw(rng, bowl.get("radius", 0.075)),
        bowl_height=_draw(rng, bowl.get("height", 0.05)),
        bowl_colour=BOWL_COLOURS[int(rng.integers(len(BOWL_COLOURS)))],
        food_count=int(food.get("count", 90)), food_radius=float(food.get("radius", 0.006)),
        food_mass=float(food.get("mass", 0.0015)),
        spoon_azimuth=math.radians(_draw(rng, spoon.get("azimuth_deg", 200.0))),
        spoon_handle_length=_draw(rng, spoon.get("handle_length", 0.13)),
        spoon_handle_radius=_draw(rng, spoon.get("handle_radius", 0.0055)),
        spoon_colour=SPOON_COLOURS[int(rng.integers(len(SPOON_COLOURS)))],
        head_centre=head, face_yaw=math.radians(_draw(rng, user.get("face_yaw_deg", -90.0))),
        head_radius=float(user.get("head_radius", 0.09)),
        mouth_region=dict(user.get("mouth_region", {})),
        bite_delay_s=float(user.get("bite_delay_s", 0.8)),
        done_delay_s=float(user.get("done_delay_s", 1.0)),
        says_done=bool(user.get("says_done", True)))
    spec.distractors = _place_distractors(cfg.get("distractors", []), spec, rng)
    return spec


def _place_distractors(items: list[dict], spec: FeedingSpec,
                       rng: np.random.Generator) -> list[dict]:
    """Pens and markers on the table, clear of the bowl and of the spoon's handle."""
    out: list[dict] = []
    c = spec.bowl_centre
    end_dir = np.array([math.cos(spec.spoon_azimuth), math.sin(spec.spoon_azimuth), 0.0])
    handle_end = c + end_dir * (spec.bowl_radius + 0.08)
    half = np.array(spec.table_size) / 2 - 0.06
    for item in items:
        length = _draw(rng, item.get("length", 0.14))
        for _ in range(200):
            ang = float(rng.uniform(-math.pi, math.pi))
            dist = spec.bowl_radius + 0.04 + length / 2 + float(rng.uniform(0.0, 0.10))
            centre = c + dist * np.array([math.cos(ang), math.sin(ang), 0.0])
            yaw = float(rng.uniform(0, math.pi))
            ax = np.array([math.cos(yaw), math.sin(yaw), 0.0])
            ends = [centre + ax * length / 2, centre - ax * length / 2, centre]
            if min(np.linalg.norm((e - handle_end)[:2]) for e in ends) < 0.09:
                continue
            if any(np.linalg.norm((centre - q["centre"])[:2]) < 0.10 for q in out):
                continue
            if np.any(np.abs(centre[:2] - spec.table_centre) > half):
                continue
            if min(np.linalg.norm((e - c)[:2]) for e in ends) < spec.bowl_radius + 0.025:
                continue
            break
        out.append({"kind": item.get("kind", "pen"), "centre": centre, "axis": ax,
                    "length": length,
                    "colour": ROD_COLOURS[int(rng.integers(len(ROD_COLOURS)))]})
    return out


# ---------------------------------------------------------------------------------- the spoon
def _box(size, xyz, rgba=None) -> str:
    geom = f'<geometry><box size="{size[0]:.5f} {size[1]:.5f} {size[2]:.5f}"/></geometry>'
    origin = f'<origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/>'
    return geom, origin


def spoon_urdf(path: Path, handle_length: float, handle_radius: float, rgba) -> Path:
    """Write the spoon's URDF: ``tip`` (tray + neck) and ``handle`` joined by a fixed joint."""
    L, W, H, T = SCOOP_LEN, SCOOP_W, SCOOP_RIM, SCOOP_PLATE
    wall = SCOOP_WALL
    parts = [((L + 2 * wall, W + 2 * wall, T), (0, 0, -T / 2)),             # floor
             ((L + 2 * wall, wall, H), (0, W / 2 + wall / 2, H / 2)),       # side rims
             ((L + 2 * wall, wall, H), (0, -W / 2 - wall / 2, H / 2)),
             ((wall, W, H * FRONT_LIP), (-L / 2 - wall / 2, 0, H * FRONT_LIP / 2)),  # front lip
             ((wall, W, H), (L / 2 + wall / 2, 0, H / 2))]                  # back rim
    colour = " ".join(f"{v:.3f}" for v in rgba)

    def rod(length: float, x0: float) -> tuple[str, str]:
        """A flat handle (an adaptive spoon's): as wide as the rod's diameter, 0.7 as thick,
        so the finger pads meet faces (a contact patch resists the spoon pivoting)."""
        geom = (f'<geometry><box size="{length:.5f} {2 * handle_radius:.5f} '
                f'{1.4 * handle_radius:.5f}"/></geometry>')
        origin = f'<origin xyz="{x0 + length / 2:.5f} 0 {HANDLE_RISE:.5f}"/>'
        return geom, origin

    tip_shapes = [_box(s, xyz) for s, xyz in parts] + [rod(NECK_LEN, L / 2 + wall)]
    handle_len = handle_length - NECK_LEN
    handle_shape = rod(handle_len, 0.0)

    def link(name: str, shapes, mass: float, com_x: float, inertia: float) -> str:
        body = "".join(f"<visual>{o}{g}<material name=\"m\"><color rgba=\"{colour}\"/>"
                       f"</material></visual><collision>{o}{g}</collision>" for g, o in shapes)
        return (f'<link name="{name}"><inertial><origin xyz="{com_x:.5f} 0 0"/>'
                f'<mass value="{mass}"/><inertia ixx="{inertia}" ixy="0" ixz="0" '
                f'iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>{body}</link>')

    x_joint = L / 2 + wall + NECK_LEN
    xml = ('<?xml version="1.0"?><robot name="spoon">'
           + link("tip", tip_shapes, 0.018, 0.0, 6e-6)   # base frame = inertial frame
           + link("handle", [handle_shape], 0.022, handle_len / 2, 3e-5)
           + f'<joint name="neck" type="fixed"><parent link="tip"/><child link="handle"/>'
             f'<origin xyz="{x_joint:.5f} 0 0"/></joint></robot>')
    path.write_text(xml.replace("><link", ">\n<link").replace("><joint", ">\n<joint")
                    .replace("<collision>", "\n<collision>") + "\n")
    return path


spoon_end_offset = end_offset


# ---------------------------------------------------------------------------------- the scene
class FeedingScene:
    """Builds the feeding world and scores it: food on the spoon, delivered, spilled, tilt."""

    def __init__(self, client: int, spec: FeedingSpec, assets: AssetDir | None = None) -> None:
        self.client = client
        self.spec = spec
        self.assets = assets or AssetDir()
        self.table = add_table(client, spec.table_centre, spec.table_size, spec.table_height)
        self.bowl = self._add_bowl()
        self.spoon = self._add_spoon()    # the spoon left in the bowl, then food poured over
        self.settle(0.3, 1.0 / 240.0)
        self.food = self._add_food()
        self.settle(1.0, 1.0 / 240.0)
        self.distractors = [self._add_distractor(d) for d in spec.distractors]
        self.user = self._add_user()
        self.eaten: set[int] = set()
        self.time = 0.0
        self._user_said: list[str] = []
        self._in_mouth_since: float | None = None
        self._done_at: float | None = None
        self.scorer = BiteScorer(self)
        self.grip: SoftGrip | None = None

    # --- building ---------------------------------------------------------------------------
    def _add_bowl(self) -> dict:
        """A static bowl: the visual is a smooth mesh; the collision a ring of thin convex
        boxes following its wall profile (concave triangle meshes cost ~10 ms per step with
        a bowl of food; convex boxes ~1 ms)."""
        s = self.spec
        verts, faces = bowl_mesh(s.bowl_radius, s.bowl_height, thickness=0.006)
        path = write_obj(self.assets.file(f"pbowl_{s.bowl_radius:.3f}_{s.bowl_height:.3f}.obj"),
                         verts, faces)
        R, H, wall = s.bowl_radius, s.bowl_height, 0.006
        t = np.linspace(0.0, 1.0, 5)
        prof = np.column_stack([R * (0.45 + 0.55 * np.sin(t * math.pi / 2)), H * t])
        n_seg = 24
        types, halves, poss, quats = [], [], [], []
        foot = 0.45 * R
        types.append(p.GEOM_CYLINDER)
        halves.append([0, 0, 0])
        poss.append([0, 0, wall / 2])
        quats.append([0, 0, 0, 1])
        for k in range(n_seg):
            a = 2 * math.pi * k / n_seg
            for (r0, z0), (r1, z1) in zip(prof[:-1], prof[1:], strict=True):
                seg = math.hypot(r1 - r0, z1 - z0)
                slope = math.atan2(z1 - z0, r1 - r0)          # wall angle from the horizontal
                rm, zm = (r0 + r1) / 2, (z0 + z1) / 2
                width = 2 * math.pi * max(r0, r1) / n_seg * 1.08
                # box: local x along the profile, y tangential, z through the wall (thickness)
                rc, zc = rm - math.sin(slope) * wall / 2, zm + math.cos(slope) * wall / 2
                q = p.getQuaternionFromEuler([0.0, -slope, a])
                types.append(p.GEOM_BOX)
                halves.append([seg / 2 + 0.001, width / 2, wall / 2])
                poss.append([rc * math.cos(a), rc * math.sin(a), zc])
                quats.append(list(q))
        # one URDF link holding every piece as a <collision> (a compound the loader builds)
        cols = []
        for kind, half, pos, quat in zip(types, halves, poss, quats, strict=True):
            rpy = p.getEulerFromQuaternion(quat)
            if kind == p.GEOM_CYLINDER:
                geom = f'<cylinder radius="{foot:.5f}" length="{wall:.5f}"/>'
            else:
                geom = f'<box size="{2 * half[0]:.5f} {2 * half[1]:.5f} {2 * half[2]:.5f}"/>'
            cols.append(f'<collision><origin xyz="{pos[0]:.5f} {pos[1]:.5f} {pos[2]:.5f}" '
                        f'rpy="{rpy[0]:.5f} {rpy[1]:.5f} {rpy[2]:.5f}"/><geometry>{geom}'
                        '</geometry></collision>')
        rgba = " ".join(f"{v:.3f}" for v in s.bowl_colour)
        urdf = self.assets.file(f"pbowl_{s.bowl_radius:.3f}_{s.bowl_height:.3f}.urdf")
        # one element per line: pybullet's URDF reader failed on some lengths of one long line
        urdf.write_text("\n".join([
            '<?xml version="1.0"?>', '<robot name="bowl">', '<link name="bowl">',
            '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" '
            'izz="0"/></inertial>',
            f'<visual><geometry><mesh filename="{path}"/></geometry><material name="b"><color '
            f'rgba="{rgba}"/></material></visual>', *cols, '</link>', '</robot>', '']))
        body = p.loadURDF(str(urdf), s.bowl_centre.tolist(), useFixedBase=True,
                          physicsClientId=self.client)
        p.changeDynamics(body, -1, lateralFriction=0.5, physicsClientId=self.client)
        parts = [body]
        return {"body": body, "parts": parts, "centre": s.bowl_centre.copy(),
                "radius": s.bowl_radius, "height": s.bowl_height}

    def _add_food(self) -> list[int]:
        s = self.spec
        r = s.food_radius
        col = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=self.client)
        vis = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=list(FOOD_COLOUR),
                                  physicsClientId=self.client)
        rng = np.random.default_rng(int(s.food_count * 1000 + s.bowl_radius * 1e5))
        bodies = []
        step = 2.05 * r
        k = 0
        layer = 0
        while k < s.food_count:
            # a low mound: wider than the floor (a mound as high as the rim lifts the spoon
            # out of the bowl), narrower than the bowl at its height (deep in the middle)
            z = s.bowl_centre[2] + s.bowl_height + r + layer * step + 0.01   # poured over
            inner = s.bowl_radius * FOOD_SPREAD - r
            n_side = max(1, int(2 * inner / step))
            for i in range(n_side):
                for j in range(n_side):
                    if k >= s.food_count:
                        break
                    x = -inner + (i + 0.5) * step + rng.uniform(-1e-3, 1e-3)
                    y = -inner + (j + 0.5) * step + rng.uniform(-1e-3, 1e-3)
                    if math.hypot(x, y) > inner:
                        continue
                    pos = s.bowl_centre + [x, y, 0.0]
                    pos[2] = z
                    b = p.createMultiBody(s.food_mass, col, vis, pos.tolist(),
                                          physicsClientId=self.client)
                    p.changeDynamics(b, -1, lateralFriction=0.7, rollingFriction=0.0008,
                                     spinningFriction=0.0008, restitution=0.0,
                                     linearDamping=0.2, angularDamping=0.4,
                                     physicsClientId=self.client)
                    bodies.append(b)
                    k += 1
            layer += 1
        return bodies

    def _add_spoon(self) -> dict:
        """The spoon leans in the bowl: scoop on the food near the centre, handle over the rim."""
        s = self.spec
        path = spoon_urdf(self.assets.file(f"spoon_{s.spoon_handle_length:.3f}.urdf"),
                          s.spoon_handle_length, s.spoon_handle_radius, s.spoon_colour)
        d = np.array([math.cos(s.spoon_azimuth), math.sin(s.spoon_azimuth), 0.0])
        # elevation: the handle rests on the rim, the scoop's front edge on the bowl's floor
        rim = s.bowl_centre + d * s.bowl_radius + [0, 0, s.bowl_height]
        scoop = s.bowl_centre - d * 0.005
        floor = s.bowl_centre[2] + 0.006
        theta = math.radians(25.0)
        for _ in range(3):
            scoop[2] = floor + (SCOOP_LEN / 2 + SCOOP_WALL) * math.sin(theta) + SCOOP_PLATE + 0.003
            theta = math.atan2(rim[2] + s.spoon_handle_radius + 0.004 - scoop[2],
                               np.linalg.norm((rim - scoop)[:2]))
        x = np.array([math.cos(s.spoon_azimuth) * math.cos(theta),
                      math.sin(s.spoon_azimuth) * math.cos(theta), math.sin(theta)])
        y = np.cross([0.0, 0.0, 1.0], x)
        y /= np.linalg.norm(y)
        z = np.cross(x, y)
        R = np.column_stack([x, y, z])
        body = p.loadURDF(str(path), scoop.tolist(), rot_to_quat(R), physicsClientId=self.client)
        for link in (-1, 0):
            p.changeDynamics(body, link, lateralFriction=1.0, spinningFriction=0.003,
                             rollingFriction=0.0005, physicsClientId=self.client)
        return {"body": body, "tip_link": -1, "handle_link": 0, "path": path}

    def _add_distractor(self, d: dict) -> dict:
        if d["kind"] == "marker":
            r = 0.009
            rod = add_rod(self.client, d["centre"] + [0, 0, r + 0.0005], d["axis"], d["length"],
                          r, d["colour"], cap=(0.045, r + 0.0006))
        else:
            r = 0.005
            rod = add_rod(self.client, d["centre"] + [0, 0, r], d["axis"], d["length"], r,
                          d["colour"])
        rod["kind"] = d["kind"]
        return rod

    def _add_user(self) -> dict:
        """A seated person: torso, neck, head (skull sphere), lips patch; one static body."""
        s = self.spec
        f = np.array([math.cos(s.face_yaw), math.sin(s.face_yaw), 0.0])
        yaw_q = [0.0, 0.0, math.sin((s.face_yaw) / 2), math.cos((s.face_yaw) / 2)]
        hc = s.head_centre
        below = 0.035
        lips_out = math.sqrt(s.head_radius ** 2 - below ** 2)
        mouth = hc + f * lips_out - [0, 0, below]
        shapes = [  # (shape kwargs, position in the yaw frame (x = face direction), rgba)
            ({"shapeType": p.GEOM_SPHERE, "radius": s.head_radius}, [0, 0, 0], SKIN_COLOUR),
            ({"shapeType": p.GEOM_CYLINDER, "radius": 0.055, "length": 0.12},
             [-0.01, 0, -s.head_radius - 0.04], SKIN_COLOUR),
            ({"shapeType": p.GEOM_BOX, "halfExtents": [0.11, 0.20, 0.30]},
             [-0.06, 0, -s.head_radius - 0.10 - 0.30], SHIRT_COLOUR),
        ]
        bodies = []
        for kw, pos, rgba in shapes:
            wp, wq = p.multiplyTransforms(hc.tolist(), yaw_q, pos, [0, 0, 0, 1])
            vkw = dict(kw)
            ckw = dict(kw)
            if kw["shapeType"] == p.GEOM_CYLINDER:
                ckw["height"] = ckw.pop("length")
            vis = p.createVisualShape(rgbaColor=list(rgba), physicsClientId=self.client, **vkw)
            col = p.createCollisionShape(physicsClientId=self.client, **ckw)
            bodies.append(p.createMultiBody(0, col, vis, wp, wq, physicsClientId=self.client))
        # lips: a thin visual-only box on the skull's surface (what a face tracker would find)
        lips_vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[0.004, 0.022, 0.008],
                                       rgbaColor=list(LIPS_COLOUR), physicsClientId=self.client)
        lp = mouth + f * 0.001
        p.createMultiBody(0, -1, lips_vis, lp.tolist(), yaw_q, physicsClientId=self.client)
        region = {"depth": 0.06, "half_width": 0.03, "half_height": 0.025, **s.mouth_region}
        return {"bodies": bodies, "head": bodies[0], "mouth": mouth, "face_dir": f,
                "region": region, "torso_top": hc[2] - s.head_radius - 0.10}

    # --- per-step bookkeeping --------------------------------------------------------------
    def settle(self, seconds: float, dt: float) -> None:
        """Let the food and the spoon come to rest before anything looks at the scene."""
        for _ in range(int(seconds / dt)):
            p.stepSimulation(physicsClientId=self.client)

    def spoon_frame(self) -> np.ndarray:
        pos, quat = p.getBasePositionAndOrientation(self.spoon["body"],
                                                    physicsClientId=self.client)
        T = np.eye(4)
        T[:3, :3] = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        T[:3, 3] = pos
        return T

    def food_positions(self) -> np.ndarray:
        return np.array([p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0]
                         for b in self.food], dtype=float).reshape(-1, 3)

    def on_spoon(self, pts: np.ndarray | None = None) -> np.ndarray:
        """Mask of food pieces resting in the scoop: the centre inside the rim's inner walls
        (a piece perched on a rim or the low front lip, its centre over the wall, falls off on
        the way and is not counted), on or above the floor."""
        pts = self.food_positions() if pts is None else pts
        T = self.spoon_frame()
        local = (pts - T[:3, 3]) @ T[:3, :3]
        r = self.spec.food_radius
        inside = ((np.abs(local[:, 0]) < SCOOP_LEN / 2)
                  & (np.abs(local[:, 1]) < SCOOP_W / 2)
                  & (local[:, 2] > 0.0) & (local[:, 2] < SCOOP_RIM + 2.5 * r))
        eaten = np.array([b in self.eaten for b in self.food], dtype=bool)
        return inside & ~eaten

    def in_bowl(self, pts: np.ndarray) -> np.ndarray:
        c = self.bowl["centre"]
        d = np.linalg.norm((pts - c)[:, :2], axis=1)
        return (d < self.bowl["radius"]) & (pts[:, 2] > c[2]) & (pts[:, 2] < c[2] +
                                                                 self.bowl["height"] + 0.01)

    def in_mouth(self, pts: np.ndarray) -> np.ndarray:
        u = self.user
        f = u["face_dir"]
        side = np.cross([0.0, 0.0, 1.0], f)
        rel = pts - u["mouth"]
        reg = u["region"]
        along, lat, up = rel @ f, rel @ side, rel[:, 2]
        return ((along > -0.01) & (along < reg["depth"]) & (np.abs(lat) < reg["half_width"])
                & (np.abs(up) < reg["half_height"]))

    def spoon_over_bowl(self) -> bool:
        """The scoop's centre is inside the rim's circle seen from above: whatever falls off it
        falls back into the bowl."""
        o = self.spoon_frame()[:3, 3]
        c = self.bowl["centre"]
        return bool(np.linalg.norm((o - c)[:2]) < self.bowl["radius"])

    def tilt_deg(self) -> float:
        z = self.spoon_frame()[:3, 2]
        return float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0))))

    def head_clearance(self, robot: int, limit: float = 0.25) -> float:
        """Closest approach (m) of the robot or the spoon's handle to the user's body."""
        best = limit
        for b in self.user["bodies"]:
            for c in p.getClosestPoints(robot, b, limit, physicsClientId=self.client):
                best = min(best, float(c[8]))
            for c in p.getClosestPoints(self.spoon["body"], b, limit, linkIndexA=0,
                                        physicsClientId=self.client):
                best = min(best, float(c[8]))
        return best

    def update(self, t: float, arm_speed: float) -> None:
        """The grip model, then the simulated user: takes the bite from a spoon held still in
        the mouth region."""
        self.time = t
        if self.grip is not None:
            self.grip.step()
        pts = self.food_positions()
        T = self.spoon_frame()
        scoop_in = bool(self.in_mouth(T[:3, 3][None])[0])
        if scoop_in and arm_speed < 0.02:
            if self._in_mouth_since is None:
                self._in_mouth_since = t
            elif t - self._in_mouth_since >= self.spec.bite_delay_s:
                self._take_bite(pts)
        else:
            self._in_mouth_since = None
        if self._done_at is not None and t >= self._done_at:
            self._done_at = None
            if self.spec.says_done:
                self._user_said.append("done")
        self.scorer.step(t, pts)

    def _take_bite(self, pts: np.ndarray) -> None:
        bite = self.on_spoon(pts) & self.in_mouth(pts)
        ids = [b for b, m in zip(self.food, bite, strict=True) if m]
        for b in ids:          # eaten: out of the world
            self.eaten.add(b)
            p.resetBasePositionAndOrientation(b, [5.0 + 0.05 * len(self.eaten), 5.0, 0.05],
                                              [0, 0, 0, 1], physicsClientId=self.client)
            p.changeDynamics(b, -1, mass=0.0, physicsClientId=self.client)
        self.scorer.delivered(len(ids))
        self._in_mouth_since = float("inf")     # one bite per visit of the mouth
        if self._done_at is None:
            self._done_at = self.time + self.spec.done_delay_s

    def user_commands(self) -> list[str]:
        out, self._user_said = self._user_said, []
        return out

    def measure(self) -> dict[str, Any]:
        return self.scorer.summary()


FINGER_LINKS = (9, 10)
HAND_LINK = 8
GRIP_MIN_FORCE = 2.0       # N on each pad to count as gripping
GRIP_MAX_FORCE = 300.0     # N (and N m) the patch constraint may apply: stiffer than the pads
GRIP_SETTLED = 5e-5        # m per two steps: the fingers have stopped closing
GRIP_OPENED = 0.0015       # m: the fingers opened this much past the handle -> released


class SoftGrip:
    """A soft-finger model of the pads' friction patch on the spoon's flat handle.

    pybullet resolves a finger pad on a 1 cm handle as one or two stiff point contacts, so a
    held spoon pivots about the closing axis and shuttles between the two position-controlled
    fingers (5-12 deg of wobble measured in transport) -- no rubber pad does that.  So, once
    both pads press on the handle (each >= GRIP_MIN_FORCE N), the patch takes over: the spoon
    is tied to the hand by a fixed constraint, the pad-handle point contacts are switched off,
    the pads stay where the handle stopped them, and the tactile sensors keep reporting the
    squeeze they measured.  The patch lets go the moment the fingers open past the handle (an
    open command, a slip fault); then the contacts are back.  Skills never see the model.
    """

    def __init__(self, client: int, robot: Any, spoon: int, handle_link: int) -> None:
        self.client, self.robot, self.spoon, self.handle_link = client, robot, spoon, handle_link
        self.cid: int | None = None
        self.width = 0.0
        self._last_width = 0.0
        self._k = 0

    def _pad_forces(self) -> list[float]:
        out = []
        for link in FINGER_LINKS:
            cs = p.getContactPoints(self.robot.body, self.spoon, link, self.handle_link,
                                    physicsClientId=self.client)
            out.append(float(sum(c[9] for c in cs)))
        return out

    def _contacts(self, on: bool) -> None:
        for link in FINGER_LINKS:
            p.setCollisionFilterPair(self.robot.body, self.spoon, link, self.handle_link,
                                     int(on), physicsClientId=self.client)

    def step(self) -> None:
        self._k += 1
        if self._k % 2:
            return
        if self.cid is None:
            width, self._last_width = self.robot.gripper_width(), self.width
            self.width = width
            forces = self._pad_forces()
            if min(forces) >= GRIP_MIN_FORCE and abs(width - self._last_width) < GRIP_SETTLED:
                self._engage(forces)      # both pads press and the fingers have stopped
        elif self.robot.gripper_width() > self.width + GRIP_OPENED:
            self.release()

    def _engage(self, forces: list[float]) -> None:
        body = self.robot.body
        hand = p.getLinkState(body, HAND_LINK, physicsClientId=self.client)
        sp = p.getBasePositionAndOrientation(self.spoon, physicsClientId=self.client)
        inv_pos, inv_q = p.invertTransform(hand[0], hand[1])
        rel_pos, rel_q = p.multiplyTransforms(inv_pos, inv_q, sp[0], sp[1])
        self.cid = p.createConstraint(body, HAND_LINK, self.spoon, -1, p.JOINT_FIXED,
                                      [0, 0, 0], rel_pos, [0, 0, 0], rel_q,
                                      physicsClientId=self.client)
        p.changeConstraint(self.cid, maxForce=GRIP_MAX_FORCE, physicsClientId=self.client)
        self.width = self.robot.gripper_width()
        self._contacts(False)
        self.robot.patch = (self.width, (forces[0], forces[1]))

    def release(self) -> None:
        if self.cid is not None:
            p.removeConstraint(self.cid, physicsClientId=self.client)
            self.cid = None
        self._contacts(True)
        self.robot.patch = None

    @property
    def holding(self) -> bool:
        return self.cid is not None


class BiteScorer:
    """Per-bite evaluation, segmented by the executive's actions (evaluator side only).

    A bite opens at the first ``grabFood`` after the previous bite's ``feedUser`` (or after the
    grasp) and closes when ``traceBack`` ends or the run ends.  ``food_on_spoon`` is counted
    when the last scoop of the bite ends; pieces that were in the bowl or on the spoon when the
    bite opened and end it neither there nor eaten are ``spilled`` (dropped on the way, or
    pushed over the bowl's rim by the scoop).  Tilt is tracked while the spoon
    carries food during ``feedUser`` (the transport); the run's ``carry_max_tilt_deg`` also
    whenever food is carried outside the rim's circle (not over the bowl, where the scoop tilts
    on purpose and what falls falls back in); head clearance over the whole bite.
    """

    def __init__(self, scene: FeedingScene) -> None:
        self.scene = scene
        self.bites: list[dict[str, Any]] = []
        self.current: dict[str, Any] | None = None
        self.phase = ""
        self.in_play: set[int] = set()
        self.robot = -1
        self.food_on_user = 0
        self.carry_tilt_max = 0.0
        self.carry_tilt_at: dict[str, Any] = {}
        self._k = 0

    def note_action(self, name: str, status: str, t: float, sim_s: float | None) -> None:
        if status == "start":
            if name == "grabFood" and (self.current is None or self.current["_fed"]):
                self._close(t)
                self.current = {"bite": len(self.bites) + 1, "food_on_spoon": 0,
                                "delivered": 0, "spilled": 0, "scoops": 0, "scoop_log": [],
                                "max_tilt_deg": 0.0, "min_head_clearance_m": None,
                                "actions": {}, "t_start": round(t, 3), "_fed": False}
                self.in_play = self._in_play()
            self.phase = name
            if self.current is not None and name == "feedUser":
                self.current["_fed"] = True
            return
        self.phase = ""
        if self.current is None:
            return
        self.current["actions"].setdefault(name, []).append(
            {"status": status, "sim_s": round(float(sim_s or 0.0), 3)})
        if name == "grabFood":
            pts = self.scene.food_positions()
            mask = self.scene.on_spoon(pts)
            self.current["scoops"] += 1
            self.current["food_on_spoon"] = int(mask.sum())
            # per scoop: the true count and the action's result (its verify is the camera's
            # FoodOnSpoon), so a benchmark can score the food check itself
            self.current["scoop_log"].append({"on_spoon": int(mask.sum()), "status": status})
        if name == "traceBack" and status != "start":
            self._close(t)

    def delivered(self, n: int) -> None:
        if self.current is not None:
            self.current["delivered"] += n

    def step(self, t: float, pts: np.ndarray) -> None:
        self._k += 1
        if self.current is None or self._k % 4:
            return
        carrying = bool(self.scene.on_spoon(pts).any())
        if carrying:
            tilt = self.scene.tilt_deg()
            # the scoop tilts on purpose over the bowl; the transport is counted everywhere
            if self.phase == "feedUser" or not self.scene.spoon_over_bowl():
                if tilt > self.carry_tilt_max:
                    self.carry_tilt_max = tilt
                    self.carry_tilt_at = {"t": round(t, 2), "action": self.phase or "-"}
            if self.phase == "feedUser":
                self.current["max_tilt_deg"] = max(self.current["max_tilt_deg"], tilt)
        if self.robot >= 0:
            d = self.scene.head_clearance(self.robot)
            old = self.current["min_head_clearance_m"]
            self.current["min_head_clearance_m"] = d if old is None else min(old, d)

    def _close(self, t: float) -> None:
        if self.current is None:
            return
        spilled = {b for b in self.in_play - self._in_play() if b not in self.scene.eaten}
        self.current["spilled"] = len(spilled)
        self.current["t_end"] = round(t, 3)
        self.current.pop("_fed", None)
        self.current["max_tilt_deg"] = round(self.current["max_tilt_deg"], 2)
        mc = self.current["min_head_clearance_m"]
        self.current["min_head_clearance_m"] = None if mc is None else round(mc, 4)
        self.bites.append(self.current)
        self.current = None

    def _in_play(self) -> set[int]:
        """Pieces in the bowl or on the spoon, not eaten."""
        pts = self.scene.food_positions()
        keep = self.scene.on_spoon(pts) | self.scene.in_bowl(pts)
        return {b for b, k in zip(self.scene.food, keep, strict=True)
                if k and b not in self.scene.eaten}

    def _on_user(self) -> int:
        n = 0
        for b in self.scene.food:
            if b in self.scene.eaten:
                continue
            for u in self.scene.user["bodies"]:
                if p.getContactPoints(b, u, physicsClientId=self.scene.client):
                    n += 1
                    break
        return n

    def summary(self) -> dict[str, Any]:
        self._close(self.scene.time)
        return {"bites": [dict(b) for b in self.bites],
                "delivered_total": int(sum(b["delivered"] for b in self.bites)),
                "food_on_user": self._on_user(),
                "carry_max_tilt_deg": round(self.carry_tilt_max, 2),
                "carry_max_tilt_at": self.carry_tilt_at,
                "food_left_in_bowl": int(self.scene.in_bowl(self.scene.food_positions()).sum()),
                "food_spilled": len(self.scene.food) - len(self.scene.eaten)
                - len(self._in_play()),
                # the state the run leaves the spoon in (e.g. after a stop): level, still
                # carrying its food, still in the hand
                "spoon_tilt_at_end_deg": round(self.scene.tilt_deg(), 2),
                "food_on_spoon_at_end": int(self.scene.on_spoon().sum()),
                "spoon_held_at_end": bool(self.scene.grip is not None
                                          and self.scene.grip.holding)}
