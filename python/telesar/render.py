"""Still pictures of the slave arm: a strip of frames rendered offscreen by MuJoCo.

Rendering needs an OpenGL context (EGL, OSMesa or a display). It runs in a
child process (``python -m telesar.render``) so that a machine without one
only loses the picture: :func:`render_strip` then returns the reason.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

WIDTH, HEIGHT = 360, 300  # [px] per frame


def _render(qpos: np.ndarray, labels: list[str], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mujoco

    from telesar.data import SCENE_XML

    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = [0.2, -0.2, 1.15]
    camera.distance, camera.azimuth, camera.elevation = 1.3, 150.0, -15.0
    fig, axes = plt.subplots(1, len(qpos), figsize=(2.6 * len(qpos), 2.4), squeeze=False)
    for ax, q, label in zip(axes[0], qpos, labels, strict=True):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        renderer.update_scene(data, camera)
        ax.imshow(renderer.render())
        ax.set_title(label, fontsize=8)
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def render_strip(
    qpos: np.ndarray, labels: list[str], out: Path | str, timeout: float = 120.0
) -> str | None:
    """Renders the slave at each row of qpos (n, 7) [rad] into one PNG; None or why not."""
    out = Path(out)
    with tempfile.TemporaryDirectory() as tmp:
        frames = Path(tmp) / "frames.npz"
        np.savez(frames, qpos=np.asarray(qpos, dtype=float), labels=np.array(labels))
        env = dict(os.environ)
        env.setdefault("MUJOCO_GL", "egl")
        try:
            done = subprocess.run(
                [sys.executable, "-m", "telesar.render", str(frames), str(out)],
                env=env,
                capture_output=True,
                text=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            return "rendering timed out"
    if done.returncode != 0 or not out.exists():
        lines = (done.stderr or done.stdout).strip().splitlines()
        return f"rendering unavailable ({lines[-1] if lines else 'no OpenGL'})"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description="render a strip of slave-arm frames")
    parser.add_argument("frames", help=".npz with qpos (n, 7) and labels (n,)")
    parser.add_argument("out", help="PNG to write")
    args = parser.parse_args()
    frames = np.load(args.frames)
    _render(frames["qpos"], [str(s) for s in frames["labels"]], Path(args.out))


if __name__ == "__main__":
    main()
