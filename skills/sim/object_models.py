"""The offline modelling stage of the known-object detector (thesis ch. 2, MOPED): a world
file's ``model: true`` object is rendered alone, from 38 views round it at each of two
distances, in a scratch physics client, and its sparse keypoint model built from those views
(skills/perception/object_model.py).  What goes in is what a product's model is made from --
its printed faces and its size as the world file states them -- never the seeded scene.

The views are rendered as the run's camera renders (the EGL renderer: its texture filtering
is what the camera sees), in a process of their own -- a second EGL client beside a run's
crashes pybullet.  Models are cached on disk (``$ADL_EXEC_CACHE``, default
``~/.cache/adl_exec``), keyed by the size and print: a campaign builds each once."""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from skills.perception.object_model import ObjectModel, build_model

VERSION = 3          # bump when the views or the model's recipe change
DISTANCES_M = (0.5, 1.1)   # the views' distances from the object's middle: near, and as far
#   as a head camera sees a table top from (the print's coarse features, blurred by the
#   renderer's texture filtering there, are other keypoints than its fine ones)


def cache_dir() -> Path:
    """Where models are kept: ``$ADL_EXEC_CACHE``/object_models, default under
    ``~/.cache/adl_exec`` -- or the temp folder when that cannot be written."""
    root = Path(os.environ.get("ADL_EXEC_CACHE") or Path.home() / ".cache" / "adl_exec")
    folder = root / "object_models"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        folder = Path(tempfile.gettempdir()) / "adl_exec_object_models"
        folder.mkdir(parents=True, exist_ok=True)
    return folder


ELEVATIONS_RAD = (-0.1, 0.5, 0.85)   # 6 deg below its middle, 29 and 49 deg above (a head
#   camera looks down on a table top from 40-50 deg)


def view_eyes(centre: np.ndarray, distance: float) -> list[list[float]]:
    """Twelve views round the object from ``distance`` m at each elevation, then one from
    above and one from below."""
    eyes = []
    for k in range(12):
        az = 2 * math.pi * k / 12
        for el in ELEVATIONS_RAD:
            eyes.append([centre[0] + distance * math.cos(az) * math.cos(el),
                         centre[1] + distance * math.sin(az) * math.cos(el),
                         centre[2] + distance * math.sin(el)])
    eyes += [[centre[0] + 0.01, centre[1], centre[2] + up * distance] for up in (1, -1)]
    return eyes


def render_box_model(name: str, size: list[float], texture_seed: int, assets: Any
                     ) -> ObjectModel:
    """Build the keypoint model of a printed box of ``size`` (x, y, z m), its frame at its
    middle, from renders of it alone."""
    import pybullet as p

    from skills.sim.camera import RGBDCamera, enable_egl
    from skills.sim.objects import textured_box_obj
    from skills.sim.quiet import quiet_c_output

    client = p.connect(p.DIRECT)
    try:
        with quiet_c_output():
            enable_egl(client)
        centre = np.array([0.0, 0.0, 1.0])
        vis = p.createVisualShape(p.GEOM_MESH, physicsClientId=client,
                                  fileName=str(textured_box_obj(assets, size, texture_seed)))
        p.createMultiBody(0, -1, vis, centre.tolist(), physicsClientId=client)
        frames = []
        eyes = [e for d in DISTANCES_M for e in view_eyes(centre, d)]
        for k, eye in enumerate(eyes):
            cfg = {"width": 640, "height": 480, "vertical_fov_deg": 45.0, "position": eye,
                   "look_at": centre.tolist(), "near": 0.1, "far": 3.0, "noise": {}}
            frames.append(RGBDCamera(client, cfg, np.random.default_rng(k)).capture())
    finally:
        p.disconnect(client)
    T_world_obj = np.eye(4)
    T_world_obj[:3, 3] = centre
    return build_model(name, frames, T_world_obj, np.asarray(size, float))


def box_model(name: str, size: list[float], texture_seed: int) -> ObjectModel:
    """The cached model, or a new one built in a process of its own (then cached)."""
    tag = "_".join(f"{s:.4f}" for s in size) + f"_{texture_seed}_v{VERSION}"
    path = cache_dir() / f"box_{tag}.npz"
    if not path.exists():
        cmd = [sys.executable, "-m", "skills.sim.object_models", "--out", str(path),
               "--seed", str(texture_seed), "--size", *map(str, size)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        if proc.returncode != 0 or not path.exists():
            raise RuntimeError(f"building the model of {name!r} failed: "
                               f"{proc.stderr.strip()[-600:]}")
    with np.load(path) as z:
        return ObjectModel(name, z["descriptors"], z["points"], z["size"])


def main(argv: list[str] | None = None) -> int:
    """``python -m skills.sim.object_models --out F --seed K --size X Y Z``: build one model
    and save it (whole or not at all: parallel campaign workers may race)."""
    from skills.sim.objects import AssetDir

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--size", type=float, nargs=3, required=True)
    args = ap.parse_args(argv)
    model = render_box_model("model", list(args.size), args.seed, AssetDir())
    tmp = args.out.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(tmp, descriptors=model.descriptors, points=model.points, size=model.size)
    tmp.replace(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
