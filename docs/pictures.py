"""Makes the README's pictures (docs/*.png) from what the examples write
under out/. From the repository root, after the examples have run:

    cargo run --release --example fine_positioning -- 2
    cargo run --release --example silhouette
    cargo run --release --example orientation_coding --no-default-features
    cargo run --release --example reinforce
    cargo run --release --example six_dof
    cargo run --release --example pick
    python3 docs/pictures.py

It makes its own virtual environment in benches/.venv (shared with the
benchmark scripts) and installs Pillow there on first use; it only scales
and places the images side by side.
"""

import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
VENV = ROOT / "benches" / ".venv"
PY = VENV / "bin" / "python"


def ensure_venv():
    """Re-runs this script inside benches/.venv, creating it if needed."""
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        return
    if not PY.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
    if subprocess.call([str(PY), "-c", "import PIL"], stderr=subprocess.DEVNULL) != 0:
        subprocess.check_call([str(PY), "-m", "pip", "install", "--quiet", "pillow"])
    os.execv(str(PY), [str(PY), __file__, *sys.argv[1:]])


def row(paths, height, out):
    """The images scaled to one height, side by side, as one PNG."""
    from PIL import Image

    images = []
    for p in paths:
        im = Image.open(ROOT / p).convert("RGB")
        images.append(im.resize((round(im.width * height / im.height), height), Image.LANCZOS))
    canvas = Image.new("RGB", (sum(i.width for i in images) + 4 * (len(images) - 1), height), "white")
    x = 0
    for im in images:
        canvas.paste(im, (x, 0))
        x += im.width + 4
    canvas.save(ROOT / out, optimize=True)
    print(f"wrote {out} ({canvas.width}×{canvas.height})")


def main():
    ensure_venv()
    row(["out/fine_positioning/start.png", "out/fine_positioning/end.png"], 240, "docs/hand_start_end.png")
    row(["out/input.png", "out/mask.png"], 240, "docs/silhouette.png")
    row(["out/orientation_coding/L_manifold.png", "out/orientation_coding/L_atan2.png"], 300, "docs/eigen_L.png")
    row(["out/reinforce/learning_slat.png"], 300, "docs/learning_slat.png")
    row(["out/six_dof/nut-orange.png"], 300, "docs/six_dof_nut.png")
    row(["out/pick/overview.png", "out/pick/hand_00.png", "out/pick/hand_02.png"], 200, "docs/pick.png")


if __name__ == "__main__":
    main()
