import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
MESHES = ROOT.parent / "shared" / "meshes"


def mesh_path(name):
    p = MESHES / name
    if not p.exists():
        pytest.fail(f"{p} is missing (the real meshes sit in ../shared/meshes beside the clone)")
    return p


def cli_binary():
    """The `conformal` CLI: $CONFORMAL_CLI, else target/{release,debug}/conformal, else built."""
    env = os.environ.get("CONFORMAL_CLI")
    if env:
        return env
    for prof in ("release", "debug"):
        p = ROOT / "target" / prof / "conformal"
        if p.exists():
            return str(p)
    subprocess.run(["cargo", "build", "--quiet", "--bin", "conformal"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "conformal")


def grid_disk(n=20, bump=0.3, seed=0):
    """A triangulated square [0,1]^2 lifted onto z = bump * sin(pi x) sin(pi y) (a disk),
    with a deterministic perturbation of the interior vertices."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
    x, y = xs.ravel(), ys.ravel()
    interior = (x > 0) & (x < 1) & (y > 0) & (y < 1)
    h = 1.0 / n
    x = x + interior * rng.uniform(-0.2, 0.2, x.shape) * h
    y = y + interior * rng.uniform(-0.2, 0.2, y.shape) * h
    z = bump * np.sin(np.pi * x) * np.sin(np.pi * y)
    V = np.stack([x, y, z], axis=1)
    idx = lambda i, j: i * (n + 1) + j
    F = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            F += [[a, b, c], [a, c, d]]
    return V, np.array(F, dtype=np.int64)


@pytest.fixture(scope="session")
def face():
    import conformal

    return conformal.read(mesh_path("face.off"))
