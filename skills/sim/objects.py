"""Scene assets for the perception benchmark and tests: tabletop objects and a knob door.

Simulator side only: every builder returns the body id and its ground truth, which only the
benchmark and tests read.  Meshes and textures are generated into ``asset_dir`` (a temp dir by
default) so nothing binary lives in the repository.

Frames: world z up.  A rod's ``axis`` is a unit vector along it; the spoon's axis points from
its scoop toward the free end of its handle.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pybullet as p

from skills.sim.door import Door, DoorSpec
from skills.sim.urdf import Shape, static_shapes


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def quat_from_z(axis) -> list[float]:
    """A quaternion (xyzw) rotating +z onto ``axis`` (pybullet cylinders lie along z)."""
    z = np.array([0.0, 0.0, 1.0])
    a = _unit(axis)
    c = float(np.dot(z, a))
    if c < -0.999999:
        return [1.0, 0.0, 0.0, 0.0]
    v = np.cross(z, a)
    q = np.array([v[0], v[1], v[2], 1.0 + c])
    return (q / np.linalg.norm(q)).tolist()


def rot_to_quat(R: np.ndarray) -> list[float]:
    """Rotation matrix -> quaternion (xyzw)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat().tolist()


@dataclass
class AssetDir:
    """Where generated meshes and textures go (a temp dir unless given)."""

    path: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="adl_assets_")))

    def file(self, name: str) -> Path:
        self.path.mkdir(parents=True, exist_ok=True)
        return self.path / name


# ---------------------------------------------------------------------------------- meshes
def write_obj(path: Path, verts: np.ndarray, faces: np.ndarray,
              uvs: np.ndarray | None = None) -> Path:
    """A Wavefront OBJ; ``uvs`` (one per vertex) enable a texture."""
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    if uvs is not None:
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in uvs]
        lines += [f"f {a + 1}/{a + 1} {b + 1}/{b + 1} {c + 1}/{c + 1}" for a, b, c in faces]
    else:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def bowl_mesh(radius: float, height: float, thickness: float = 0.006,
              n_theta: int = 64, n_prof: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A bowl as a surface of revolution (outer wall, rim, inner wall); base at z = 0."""
    t = np.linspace(0.0, 1.0, n_prof)
    # a rounded profile: radius grows from a flat foot (0.45 R) to the rim (R)
    r_out = radius * (0.45 + 0.55 * np.sin(t * math.pi / 2))
    z_out = height * t
    r_in = np.maximum(r_out - thickness, 0.0)
    z_in = np.maximum(z_out, thickness)
    prof = np.concatenate([np.column_stack([[0.0], [0.0]]), np.column_stack([r_out, z_out]),
                           np.column_stack([r_in[::-1], z_in[::-1]]),
                           np.column_stack([[0.0], [thickness]])])
    th = np.linspace(0.0, 2 * math.pi, n_theta, endpoint=False)
    n = len(prof)
    verts = np.array([[r * math.cos(a), r * math.sin(a), z] for a in th for r, z in prof])
    faces = []
    for i in range(n_theta):
        j = (i + 1) % n_theta
        for k in range(n - 1):
            a, b, c, d = i * n + k, i * n + k + 1, j * n + k + 1, j * n + k
            faces += [(a, d, c), (a, c, b)]
    return verts, np.array(faces)


def box_mesh_uv(size) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box centred at the origin whose six faces map to a 3x2 texture atlas (distinct)."""
    hx, hy, hz = np.asarray(size, float) / 2
    # (normal axis, sign): +x, -x, +y, -y, +z, -z; each face's corners counter-clockwise
    faces_def = [
        [(hx, -hy, -hz), (hx, hy, -hz), (hx, hy, hz), (hx, -hy, hz)],
        [(-hx, hy, -hz), (-hx, -hy, -hz), (-hx, -hy, hz), (-hx, hy, hz)],
        [(hx, hy, -hz), (-hx, hy, -hz), (-hx, hy, hz), (hx, hy, hz)],
        [(-hx, -hy, -hz), (hx, -hy, -hz), (hx, -hy, hz), (-hx, -hy, hz)],
        [(-hx, -hy, hz), (hx, -hy, hz), (hx, hy, hz), (-hx, hy, hz)],
        [(-hx, hy, -hz), (hx, hy, -hz), (hx, -hy, -hz), (-hx, -hy, -hz)],
    ]
    verts, uvs, faces = [], [], []
    for f, corners in enumerate(faces_def):
        col, row = f % 3, f // 3
        u0, u1 = col / 3 + 0.002, (col + 1) / 3 - 0.002
        v0, v1 = row / 2 + 0.002, (row + 1) / 2 - 0.002
        base = len(verts)
        verts += corners
        uvs += [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
        faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(verts), np.array(faces), np.array(uvs)


def feature_texture(rng: np.random.Generator, size: tuple[int, int] = (1024, 1536)) -> np.ndarray:
    """A print-like texture rich in corners and blobs (what SIFT needs), RGB uint8."""
    h, w = size
    img = np.full((h, w, 3), 235, np.uint8)
    for k in range(1400):
        c = tuple(int(x) for x in rng.integers(0, 220, 3))
        kind = rng.integers(0, 4)
        x, y = int(rng.integers(0, w)), int(rng.integers(0, h))
        s = int(rng.integers(6, 50 if k < 200 else 22))
        if kind == 0:
            cv2.circle(img, (x, y), s, c, -1)
        elif kind == 1:
            cv2.rectangle(img, (x, y), (x + s, y + int(rng.integers(6, 40))), c, -1)
        elif kind == 2:
            pts = rng.integers(-s, s, (3, 2)) + np.array([x, y])
            cv2.fillPoly(img, [pts.astype(np.int32)], c)
        else:
            txt = "".join(chr(int(v)) for v in rng.integers(65, 90, 4))
            cv2.putText(img, txt, (x, y), cv2.FONT_HERSHEY_SIMPLEX, s / 30, c, 3)
    return img


# ---------------------------------------------------------------------------------- bodies
def _box(half, rgba, at=(0.0, 0.0, 0.0)) -> Shape:
    return Shape("box", tuple(2 * h for h in half), tuple(at), rgba=tuple(rgba))


def _cyl(radius: float, length: float, rgba, at=(0.0, 0.0, 0.0)) -> Shape:
    return Shape("cylinder", (radius, length), tuple(at), rgba=tuple(rgba))


def _multi(client: int, shapes: list[dict], pos, quat=(0, 0, 0, 1)) -> list[int]:
    """Static bodies from pybullet-style shape dicts (``shapeType``, ``halfExtents`` /
    ``radius`` / ``length``, ``rgba``, ``frame_pos``): for older callers of ``static_shapes``."""
    out = []
    for d in shapes:
        at, rgba = d.get("frame_pos", [0, 0, 0]), d.get("rgba", [0.8, 0.8, 0.8, 1])
        if d["shapeType"] == p.GEOM_BOX:
            out.append(_box(d["halfExtents"], rgba, at))
        elif d["shapeType"] == p.GEOM_CYLINDER:
            out.append(_cyl(d["radius"], d["length"], rgba, at))
        else:
            out.append(Shape("sphere", (d["radius"],), tuple(at), rgba=tuple(rgba)))
    return static_shapes(client, out, pos, quat)


def add_table(client: int, centre_xy, size=(0.8, 1.2), height: float = 0.72,
              rgba=(0.55, 0.42, 0.30, 1)) -> dict:
    """A table: a 3 cm top on four legs.  Returns the body and the top's height."""
    sx, sy = size
    top = _box([sx / 2, sy / 2, 0.015], rgba, [0, 0, height - 0.015])
    legs = [_box([0.025, 0.025, (height - 0.03) / 2], rgba,
                 [dx * (sx / 2 - 0.05), dy * (sy / 2 - 0.05), (height - 0.03) / 2])
            for dx in (-1, 1) for dy in (-1, 1)]
    body = static_shapes(client, [top] + legs, [centre_xy[0], centre_xy[1], 0.0])
    return {"bodies": body, "top_z": height}


def add_bowl(client: int, assets: AssetDir, centre, radius: float, height: float,
             rgba=(0.85, 0.85, 0.9, 1)) -> dict:
    """A bowl standing on the table at ``centre`` (its base centre)."""
    verts, faces = bowl_mesh(radius, height)
    path = write_obj(assets.file(f"bowl_{radius:.3f}_{height:.3f}.obj"), verts, faces)
    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(path), rgbaColor=list(rgba),
                              physicsClientId=client)
    body = p.createMultiBody(0, -1, vis, list(centre), physicsClientId=client)
    c = np.asarray(centre, float)
    return {"body": body, "centre": c, "rim_centre": c + [0, 0, height], "radius": radius,
            "height": height}


def add_rod(client: int, centre, axis, length: float, radius: float, rgba,
            cap: tuple[float, float] | None = None) -> dict:
    """A pen- or marker-like rod (optionally with a thicker cap at the +axis end)."""
    axis = _unit(axis)
    shapes = [_cyl(radius, length, rgba)]
    if cap is not None:
        cap_len, cap_r = cap
        shapes.append(_cyl(cap_r, cap_len, [0.1, 0.1, 0.1, 1], [0, 0, length / 2 - cap_len / 2]))
    body = static_shapes(client, shapes, centre, quat_from_z(axis))
    return {"bodies": body, "centre": np.asarray(centre, float), "axis": axis, "length": length,
            "radius": radius}


SPOON_GRASP_FROM_END = 0.03  # m: the spoon's reference point, on the axis, from the handle's end


def add_spoon(client: int, scoop_centre, axis, handle_length: float = 0.13,
              handle_radius: float = 0.0045, rgba=(0.2, 0.35, 0.8, 1)) -> dict:
    """A spoon: a flat oval scoop at ``scoop_centre`` and a round handle along ``axis``.

    Truth: ``point`` on the handle's axis ``SPOON_GRASP_FROM_END`` from its free end (the grasp
    point), ``axis`` from the scoop toward the handle's end.
    """
    axis = _unit(axis)
    scoop_len, scoop_w = 0.055, 0.038
    h_centre = scoop_len / 2 + handle_length / 2  # along the axis, from the scoop centre
    shapes = [_cyl(handle_radius, handle_length, rgba, [0, 0, h_centre]),
              _box([scoop_w / 2, 0.004, scoop_len / 2], rgba)]
    # orient the scoop's flat side to face up: the body's x axis horizontal, across the spoon
    z = axis
    x = np.cross([0.0, 0.0, 1.0], z)
    x = _unit(x) if np.linalg.norm(x) > 1e-6 else np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    body = static_shapes(client, shapes, scoop_centre, rot_to_quat(R))
    c = np.asarray(scoop_centre, float)
    end = c + axis * (scoop_len / 2 + handle_length)
    return {"bodies": body, "axis": axis, "end": end,
            "point": end - axis * SPOON_GRASP_FROM_END, "radius": handle_radius,
            "scoop_centre": c}


def print_png(assets: AssetDir, texture_seed: int) -> Path:
    """The PNG of ``feature_texture(seed)`` in the asset folder (written once)."""
    png = assets.file(f"print_{texture_seed}.png")
    if not png.exists():
        tex = feature_texture(np.random.default_rng(texture_seed))
        cv2.imwrite(str(png), cv2.cvtColor(tex, cv2.COLOR_RGB2BGR))
    return png


def textured_box_obj(assets: AssetDir, size, texture_seed: int) -> Path:
    """A box mesh (centred at the origin) with its material's texture: the print of
    ``feature_texture(seed)`` -- an OBJ + MTL pair, so the EGL renderer shows it too (a texture
    set with changeVisualShape reaches only the TinyRenderer)."""
    tag = "_".join(f"{s:.3f}" for s in size) + f"_{texture_seed}"
    obj = assets.file(f"pbox_{tag}.obj")
    if obj.exists():
        return obj
    png = print_png(assets, texture_seed)
    assets.file(f"pbox_{tag}.mtl").write_text(f"newmtl print\nKd 1 1 1\nmap_Kd {png.name}\n")
    verts, faces, uvs = box_mesh_uv(size)
    mesh = write_obj(assets.file(f"pbox_{tag}.tmp"), verts, faces, uvs)
    mesh.write_text(f"mtllib pbox_{tag}.mtl\nusemtl print\n" + mesh.read_text())
    return mesh.replace(obj)


def add_textured_box(client: int, assets: AssetDir, size, position, R: np.ndarray,
                     texture_seed: int = 7) -> dict:
    """A box whose six faces carry distinct feature-rich prints (the MOPED test object)."""
    verts, faces, uvs = box_mesh_uv(size)
    tag = "_".join(f"{s:.3f}" for s in size)
    obj = assets.file(f"tbox_{tag}.obj")
    if not obj.exists():
        write_obj(obj, verts, faces, uvs)
    png = print_png(assets, texture_seed)
    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(obj), rgbaColor=[1, 1, 1, 1],
                              physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(np.asarray(size) / 2).tolist(),
                                 physicsClientId=client)
    body = p.createMultiBody(0, col, vis, list(position), rot_to_quat(R),
                             physicsClientId=client)
    tex_id = p.loadTexture(str(png), physicsClientId=client)
    p.changeVisualShape(body, -1, textureUniqueId=tex_id, physicsClientId=client)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, position
    return {"body": body, "T_world_obj": T, "size": np.asarray(size, float)}


# ---------------------------------------------------------------------------------- knob door
KNOB_RADIUS = 0.029
KNOB_STANDOFF = 0.06  # m, door face to the knob's centre


def add_knob_door(client: int, spec: DoorSpec, knob_radius: float = KNOB_RADIUS) -> dict:
    """The door of ``skills.sim.door`` without its lever, with a ball knob in the lever's place.

    Truth: ``pivot`` = the knob's centre (on its rotation axis), ``axis`` = outward door normal.
    """
    door = Door(client, DoorSpec(**{**spec.__dict__, "with_handle": False}))
    s = spec.hinge_sign
    local_y = -s * (spec.width / 2 - spec.handle_inset)
    R = door._R
    origin = np.array([spec.distance, spec.lateral, 0.0])
    axis = -R[:, 0]
    face = origin + R @ np.array([0.0, local_y, spec.handle_height])
    stem_len = KNOB_STANDOFF - knob_radius * 0.6
    metal = [0.75, 0.72, 0.55, 1]
    shapes = [_cyl(0.028, 0.008, metal, [0, 0, 0.004]),
              _cyl(0.011, stem_len, metal, [0, 0, stem_len / 2]),
              Shape("sphere", (knob_radius,), (0, 0, KNOB_STANDOFF), rgba=tuple(metal))]
    body = static_shapes(client, shapes, face, quat_from_z(axis))
    return {"door": door, "knob_bodies": body, "pivot": face + axis * KNOB_STANDOFF, "axis": axis,
            "radius": knob_radius}


# ---------------------------------------------------------------------------------- scenes
BOWL_COLOURS = [(0.92, 0.92, 0.90, 1), (0.93, 0.88, 0.72, 1), (0.70, 0.85, 0.70, 1),
                (0.72, 0.80, 0.93, 1)]
ROD_COLOURS = [(0.15, 0.30, 0.80, 1), (0.45, 0.45, 0.50, 1), (0.80, 0.15, 0.10, 1),
               (0.10, 0.10, 0.10, 1), (0.90, 0.50, 0.10, 1), (0.10, 0.55, 0.20, 1)]


def _spoon_elevation(R: float, H: float, r0: float, handle_r: float) -> tuple[float, float]:
    """The lowest handle elevation that clears the rim, and the scoop's centre height."""
    theta = math.radians(15.0)
    for _ in range(20):
        zc = 0.006 + 0.004 + 0.0275 * math.sin(theta) + 0.002
        theta = math.atan2(H + handle_r + 0.004 - zc, R + r0)
    return theta, zc


def tabletop_scene(client: int, rng: np.random.Generator, assets: AssetDir,
                   n_distractors: int = 2, with_spoon: bool = True) -> dict:
    """A table with a bowl (a spoon leaning in it) and pens/markers lying beside it.

    Returns the ground truth and a camera config (dict for ``RGBDCamera``) looking at the bowl.
    """
    table = add_table(client, [0.75, 0.0])
    z = table["top_z"]
    R = float(rng.uniform(0.06, 0.09))
    H = float(rng.uniform(0.045, 0.065))
    centre = np.array([float(rng.uniform(0.65, 0.80)), float(rng.uniform(-0.12, 0.12)), z])
    bowl = add_bowl(client, assets, centre, R, H, BOWL_COLOURS[rng.integers(len(BOWL_COLOURS))])
    truth: dict = {"table_z": z, "bowl": bowl, "distractors": []}
    if with_spoon:
        az = float(rng.uniform(-math.pi, math.pi))
        r0 = float(rng.uniform(0.0, 0.02))
        hr = float(rng.uniform(0.004, 0.0055))
        theta, zc = _spoon_elevation(R, H, r0, hr)
        theta += math.radians(float(rng.uniform(0.0, 8.0)))
        d = np.array([math.cos(az), math.sin(az), 0.0])
        axis = np.array([math.cos(az) * math.cos(theta), math.sin(az) * math.cos(theta),
                         math.sin(theta)])
        scoop = centre - d * r0 + [0.0, 0.0, zc]
        colour = ROD_COLOURS[rng.integers(len(ROD_COLOURS))]
        truth["spoon"] = add_spoon(client, scoop, axis, float(rng.uniform(0.11, 0.14)), hr,
                                   colour)
    placed: list[np.ndarray] = []
    for k in range(n_distractors):
        for _ in range(100):
            length = float(rng.uniform(0.12, 0.15))
            yaw = float(rng.uniform(0, math.pi))
            ax = np.array([math.cos(yaw), math.sin(yaw), 0.0])
            ang = float(rng.uniform(-math.pi, math.pi))
            dist = R + 0.03 + length / 2 + float(rng.uniform(0.0, 0.10))
            c = centre + dist * np.array([math.cos(ang), math.sin(ang), 0.0])
            spoon_end = truth.get("spoon", {}).get("end")
            ends = [c + ax * length / 2, c - ax * length / 2, c]
            if spoon_end is not None and min(np.linalg.norm((e - spoon_end)[:2])
                                             for e in ends) < 0.06:
                continue
            if any(np.linalg.norm((c - q)[:2]) < 0.09 for q in placed):
                continue
            if abs(c[1]) > 0.5 or not 0.4 < c[0] < 1.1:
                continue
            break
        placed.append(c)
        colour = ROD_COLOURS[rng.integers(len(ROD_COLOURS))]
        if k % 2 == 0:  # a pen
            r = float(rng.uniform(0.004, 0.0055))
            rod = add_rod(client, c + [0, 0, r], ax, length, r, colour)
        else:  # a marker with its cap
            r = float(rng.uniform(0.008, 0.010))
            rod = add_rod(client, c + [0, 0, r + 0.0005], ax, length, r, colour,
                          cap=(0.045, r + 0.0006))
        truth["distractors"].append(rod)
    az = float(rng.uniform(-0.5, 0.5))
    dist = float(rng.uniform(0.40, 0.60))
    height = float(rng.uniform(0.45, 0.65))
    eye = centre + [-dist * math.cos(az), -dist * math.sin(az), height]
    look = centre + np.concatenate([rng.uniform(-0.04, 0.04, 2), [0.0]])
    truth["camera"] = {"width": 640, "height": 480, "vertical_fov_deg": 45.0,
                       "position": eye.tolist(), "look_at": look.tolist(), "near": 0.3,
                       "far": 4.0, "noise": {"depth_sigma_at_1m": 0.0015,
                                             "depth_quantum_at_1m": 0.001,
                                             "dropout_edge_px": 1}}
    return truth
