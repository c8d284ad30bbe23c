#!/usr/bin/env python3
"""Compare the planner's LoG + Shi-Tomasi (coordinator example bench_corners)
with OpenCV's GaussianBlur + Laplacian(ksize=1) + goodFeaturesToTrack on the
same image and parameters. Run by scripts/bench-vs-opencv.sh.

Both sides are timed in alternating rounds (ours, then OpenCV, ROUNDS times)
so a busy machine hurts both alike; each round reports a median over RUNS
runs after a warm-up, and the result is the median of the round medians.
The last line is:
  bench-vs-opencv: ours X ms, opencv Y ms, ratio X/Y, corners matched M/K
where M counts OpenCV's corners that have one of ours within 1 px.
"""
import argparse
import json
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np


def opencv_pipeline(img, ksize, sigma, max_corners, quality, min_distance, block_size, float_blur):
    if float_blur:
        src = img.astype(np.float32)
    else:
        src = img
    blur = cv2.GaussianBlur(src, (ksize, ksize), sigma, sigmaY=sigma, borderType=cv2.BORDER_REFLECT_101)
    log = cv2.Laplacian(blur, cv2.CV_32F, ksize=1, borderType=cv2.BORDER_REFLECT_101)
    corners = cv2.goodFeaturesToTrack(log, max_corners, quality, min_distance, blockSize=block_size)
    return corners


def time_opencv(img, args, ksize, float_blur):
    run = lambda: opencv_pipeline(img, ksize, args.sigma, args.max_corners, args.quality,
                                  args.min_distance, args.block_size, float_blur)
    for _ in range(args.warmup):
        run()
    times = []
    corners = None
    for _ in range(args.runs):
        t0 = time.perf_counter()
        corners = run()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), corners


def run_ours(args):
    cmd = [args.ours_bin, args.image, "--sigma", str(args.sigma), "--quality", str(args.quality),
           "--min-distance", str(args.min_distance), "--block-size", str(args.block_size),
           "--max-corners", str(args.max_corners), "--runs", str(args.runs), "--warmup", str(args.warmup)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--image", required=True)
    p.add_argument("--ours-bin", required=True)
    p.add_argument("--sigma", type=float, default=2.0)
    p.add_argument("--quality", type=float, default=0.01)
    p.add_argument("--min-distance", type=float, default=10.0)
    p.add_argument("--block-size", type=int, default=3)
    p.add_argument("--max-corners", type=int, default=4000)
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--warmup", type=int, default=5)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()

    img = cv2.imread(args.image, cv2.IMREAD_GRAYSCALE)
    if img is None:
        sys.exit(f"bench-vs-opencv: cannot read {args.image}")
    ksize = 2 * max(1, int(np.ceil(3.0 * args.sigma))) + 1
    print(f"image {args.image} {img.shape[1]}x{img.shape[0]}, sigma {args.sigma}, ksize {ksize}, "
          f"quality {args.quality}, minDistance {args.min_distance}, blockSize {args.block_size}, "
          f"maxCorners {args.max_corners}, {args.runs} runs x {args.rounds} rounds, "
          f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} OpenCV threads")

    ours_ms, cv_ms, cv8_ms = [], [], []
    ours = cv_corners = None
    for r in range(args.rounds):
        ours = run_ours(args)
        ours_ms.append(ours["median_ms"])
        t, cv_corners = time_opencv(img, args, ksize, float_blur=True)
        cv_ms.append(t)
        t8, _ = time_opencv(img, args, ksize, float_blur=False)
        cv8_ms.append(t8)
        print(f"round {r + 1}: ours {ours['median_ms']:.2f} ms fused (separate calls "
              f"{ours['separate_median_ms']:.2f}: LoG {ours['separate_log_median_ms']:.2f} + "
              f"corners {ours['separate_corners_median_ms']:.2f}), opencv f32 {t:.2f} ms, "
              f"opencv u8-blur {t8:.2f} ms")

    x = statistics.median(ours_ms)
    y = statistics.median(cv_ms)
    y8 = statistics.median(cv8_ms)
    theirs = np.zeros((0, 2)) if cv_corners is None else cv_corners.reshape(-1, 2)
    mine = np.array([[c[0], c[1]] for c in ours["corners"]]).reshape(-1, 2)
    matched = 0
    exact = 0
    for q in theirs:
        if len(mine):
            d = np.sqrt(((mine - q) ** 2).sum(axis=1))
            matched += int(d.min() <= 1.0)
            exact += int(d.min() == 0.0)
    same_order = sum(1 for a, b in zip(mine, theirs) if a[0] == b[0] and a[1] == b[1])
    print(f"ours {len(mine)} corners, OpenCV {len(theirs)}; {exact} at identical pixels; "
          f"{same_order} identical in rank order; OpenCV with an 8-bit blur: {y8:.2f} ms "
          f"(ratio {x / y8:.3f})")
    print(f"bench-vs-opencv: ours {x:.2f} ms, opencv {y:.2f} ms, ratio {x / y:.3f}, "
          f"corners matched {matched}/{len(theirs)}")


if __name__ == "__main__":
    main()
