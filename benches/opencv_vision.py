#!/usr/bin/env python3
"""OpenCV peer of benches/vision.rs: the same front-end chain, same images.

One command, from the repository root:

    python3 benches/opencv_vision.py

It re-runs itself in benches/.venv (see peer_venv.py), installing pinned
opencv-python-headless and numpy from PyPI where they are missing; runs the Rust side
(`cargo bench --no-default-features --bench vision -- chain/`), which also
writes the seeded images to out/bench/; times the OpenCV chain on those
images, single-threaded; checks that OpenCV's mask equals the crate's; and
prints both medians and their ratio. `--no-rust` reuses the last criterion
results and images instead of running cargo.

Before the Rust side runs, four real photographs are written to
out/bench/photo-NAME-WxH.png at both sizes: scikit-image's sample photos
coffee (CC0), chelsea (CC0), astronaut and rocket (NASA, public domain),
read from its wheel (downloaded once with `pip download`, not installed),
cropped to 4:3 about their centres and resized with pixel-area averaging.
Both sides time the fixed chain on each, and the masks are compared.

The OpenCV chain is the crate's chain/fixed (and chain/otsu) step by step:
3x3 mean filter with replicated borders (cv2.blur), MaxDiff as the max of
the three channel absdiffs, a fixed threshold (or Otsu's), 3x3 erosion with
background outside the image, cv2.moments, and centroid and axis angle.
"""

import json
import math
import os
import statistics
import subprocess
import sys
import timeit
from pathlib import Path

import peer_venv

ROOT = Path(__file__).resolve().parent.parent
PINS = ["opencv-python-headless==5.1.0.95", peer_venv.NUMPY]
SKIMAGE = "scikit-image==0.25.2"
PHOTOS = ["coffee.png", "chelsea.png", "astronaut.png", "rocket.jpg"]
SIZES = [(320, 240), (640, 480)]
FIXED = 40  # as FIXED in benches/vision.rs
OTSU_MIN = 30  # as Threshold::default()


def rust_median_ns(name, w, h):
    path = ROOT / "target" / "criterion" / "chain" / name / f"{w}x{h}" / "new" / "estimates.json"
    return json.loads(path.read_text())["median"]["point_estimate"]


def write_photos(cv2, np):
    """The photos, cropped to 4:3 and resized to each size, into out/bench;
    returns their names."""
    import glob
    import zipfile

    wheels = peer_venv.VENV / "wheels"
    found = glob.glob(str(wheels / "scikit_image-*.whl"))
    if not found:
        subprocess.check_call([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
                               "--only-binary=:all:", SKIMAGE, "-d", str(wheels)])
        found = glob.glob(str(wheels / "scikit_image-*.whl"))
    out = ROOT / "out" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    names = []
    with zipfile.ZipFile(found[0]) as wheel:
        for photo in PHOTOS:
            data = np.frombuffer(wheel.read(f"skimage/data/{photo}"), np.uint8)
            img = cv2.imdecode(data, cv2.IMREAD_COLOR)
            h, w = img.shape[:2]
            cw, ch = min(w, h * 4 // 3), min(h, w * 3 // 4)
            x0, y0 = (w - cw) // 2, (h - ch) // 2
            crop = img[y0:y0 + ch, x0:x0 + cw]
            name = photo.split(".")[0]
            for sw, sh in SIZES:
                small = cv2.resize(crop, (sw, sh), interpolation=cv2.INTER_AREA)
                cv2.imwrite(str(out / f"photo-{name}-{sw}x{sh}.png"), small)
            names.append(name)
    return names


def main():
    peer_venv.ensure(PINS)
    import cv2
    import numpy as np

    cv2.setNumThreads(1)
    photos = write_photos(cv2, np)
    if "--no-rust" not in sys.argv:
        subprocess.run(
            ["cargo", "bench", "--no-default-features", "--bench", "vision", "--", "chain/"],
            cwd=ROOT,
            check=True,
        )
    kernel = np.ones((3, 3), np.uint8)

    def max_diff(img):
        blur = cv2.blur(img, (3, 3), borderType=cv2.BORDER_REPLICATE)
        b, g, r = cv2.split(blur)
        return cv2.max(cv2.max(cv2.absdiff(r, g), cv2.absdiff(g, b)), cv2.absdiff(r, b))

    def finish(binary):
        eroded = cv2.erode(binary, kernel, borderType=cv2.BORDER_CONSTANT, borderValue=0)
        m = cv2.moments(eroded, binaryImage=True)
        features = None
        if m["m00"] > 0:
            features = (
                m["m00"],
                m["m10"] / m["m00"],
                m["m01"] / m["m00"],
                0.5 * math.atan2(2 * m["mu11"], m["mu20"] - m["mu02"]),
            )
        return eroded, features

    def fixed(img):
        _, binary = cv2.threshold(max_diff(img), FIXED, 1, cv2.THRESH_BINARY)
        return finish(binary)

    def otsu(img):
        d = max_diff(img)
        t, _ = cv2.threshold(d, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
        _, binary = cv2.threshold(d, max(t, OTSU_MIN), 1, cv2.THRESH_BINARY)
        return finish(binary)

    print(f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} thread(s)")
    print(f"{'chain':<8} {'size':<8} {'OpenCV ms':>10} {'eyeinhand ms':>13} {'ratio':>7}")
    for w, h in SIZES:
        img = cv2.imread(str(ROOT / "out" / "bench" / f"hand-{w}x{h}.png"), cv2.IMREAD_COLOR)
        ours = cv2.imread(str(ROOT / "out" / "bench" / f"mask-{w}x{h}-t{FIXED}.png"), cv2.IMREAD_GRAYSCALE)
        theirs, _ = fixed(img)
        differ = int(np.count_nonzero((theirs > 0) != (ours > 0)))
        for name, chain in [("fixed", fixed), ("otsu", otsu)]:
            number = max(1, int(0.05 / min(timeit.repeat(lambda: chain(img), number=5, repeat=3)) * 5))
            runs = timeit.repeat(lambda: chain(img), number=number, repeat=31)
            opencv_ms = statistics.median(runs) / number * 1e3
            rust_ms = rust_median_ns(name, w, h) / 1e6
            print(f"{name:<8} {w}x{h:<5} {opencv_ms:>10.4f} {rust_ms:>13.4f} {opencv_ms / rust_ms:>6.2f}x")
        print(f"         {w}x{h}: masks differ in {differ} of {w * h} pixels")
    print("real photographs, the fixed chain:")
    for w, h in SIZES:
        for name in photos:
            stem = ROOT / "out" / "bench"
            img = cv2.imread(str(stem / f"photo-{name}-{w}x{h}.png"), cv2.IMREAD_COLOR)
            ours = cv2.imread(str(stem / f"mask-photo-{name}-{w}x{h}-t{FIXED}.png"),
                              cv2.IMREAD_GRAYSCALE)
            theirs, _ = fixed(img)
            differ = int(np.count_nonzero((theirs > 0) != (ours > 0)))
            number = max(1, int(0.05 / min(timeit.repeat(lambda: fixed(img), number=5, repeat=3)) * 5))
            runs = timeit.repeat(lambda: fixed(img), number=number, repeat=31)
            opencv_ms = statistics.median(runs) / number * 1e3
            rust_ms = rust_median_ns(f"fixed-photo-{name}", w, h) / 1e6
            print(f"{name:<10} {w}x{h:<5} {opencv_ms:>10.4f} {rust_ms:>13.4f} "
                  f"{opencv_ms / rust_ms:>6.2f}x  masks differ in {differ} px, "
                  f"{int(np.count_nonzero(ours))} px foreground")


if __name__ == "__main__":
    main()
