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
SIZES = [(320, 240), (640, 480)]
FIXED = 40  # as FIXED in benches/vision.rs
OTSU_MIN = 30  # as Threshold::default()


def rust_median_ns(name, w, h):
    path = ROOT / "target" / "criterion" / "chain" / name / f"{w}x{h}" / "new" / "estimates.json"
    return json.loads(path.read_text())["median"]["point_estimate"]


def main():
    peer_venv.ensure(PINS)
    import cv2
    import numpy as np

    cv2.setNumThreads(1)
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


if __name__ == "__main__":
    main()
