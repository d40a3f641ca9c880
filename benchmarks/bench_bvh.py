"""How fast DASKEL reads a BVH file, against bvhio and the `bvh` package.

Builds a 31-joint, 2,750-frame BVH (about 2 MB) in a temporary folder from
the shared CMU-style skeleton (cmu31_pfnn_hierarchy.bvh: its hierarchy and
its 60 frames, repeated and perturbed smoothly with a fixed seed), then
times, as medians of several runs:

- DASKEL: `read_bvh` then `Motion.world_positions()`; each alone; the writer;
- bvhio: `readAsHierarchy`, then every joint's `PositionWorld` on every frame;
- bvh: `Bvh(text)` alone (its parse: the issue's peer), and with every frame's
  channel values as floats;
- DASKEL's peak memory while loading (tracemalloc) against the arrays it keeps.

Run from the repository root:
    .venv/bin/python -m benchmarks.bench_bvh [--repeat 7] [--peer-repeat 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy

from daskel_app.skeleton.bvh import format_bvh, read_bvh

SOURCE = (
    Path(__file__).resolve().parents[1].parent
    / "shared"
    / "data"
    / "bvh"
    / "cmu31_pfnn_hierarchy.bvh"
)


def build_benchmark_file(folder: Path, frames: int = 2750, seed: int = 20) -> Path:
    """A `frames`-frame BVH on SOURCE's skeleton, written with 4 decimals."""
    text = SOURCE.read_text().replace("\r\n", "\n")
    header, data = text.split("\nMOTION\n", 1)
    rows = [line.split() for line in data.split("\n")[2:] if line.strip()]
    base = np.array(rows, dtype=float)
    channels = base.shape[1]
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / 30.0
    # Every channel: the source frames, cycled, plus three smooth sinusoids.
    amplitude = rng.uniform(3.0, 25.0, (3, channels))
    frequency = rng.uniform(0.15, 1.5, (3, channels))
    phase = rng.uniform(0.0, 2 * np.pi, (3, channels))
    waves = amplitude[:, None] * np.sin(
        2 * np.pi * frequency[:, None] * t[None, :, None] + phase[:, None]
    )
    motion = base[np.arange(frames) % len(base)] + waves.sum(axis=0)
    # The root walks forward at 1.2 m/s and bobs a few centimetres.
    motion[:, 0] = base[0, 0] + 0.05 * np.sin(0.7 * t)
    motion[:, 1] = base[0, 1] + 0.03 * np.sin(2 * np.pi * 1.8 * t)
    motion[:, 2] = base[0, 2] + 1.2 * t
    lines = [header, "MOTION", f"Frames: {frames}", "Frame Time: 0.0333333"]
    row_format = " ".join(["%.4f"] * channels)
    lines += [row_format % tuple(row) for row in motion.tolist()]
    path = folder / "cmu31_2750.bvh"
    path.write_text("\n".join(lines) + "\n")
    return path


def median_seconds(run: Callable[[], object], repeat: int) -> tuple[float, object]:
    times = []
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def bvhio_world_positions(path: Path) -> np.ndarray:
    import bvhio

    root = bvhio.readAsHierarchy(str(path))
    layout = [joint for joint, _, _ in root.layout()]
    frames = root.getKeyframeRange()[1] + 1
    positions = np.empty((frames, len(layout), 3))
    for frame in range(frames):
        root.loadPose(frame)
        for k, joint in enumerate(layout):
            positions[frame, k] = tuple(joint.PositionWorld)
    return positions


def bvh_package_parse(path: Path):
    """The `bvh` package's parse alone (its frames stay strings)."""
    import bvh

    return bvh.Bvh(path.read_text())


def bvh_package_floats(path: Path) -> list[list[float]]:
    mocap = bvh_package_parse(path)
    return [[float(value) for value in frame] for frame in mocap.frames]


def peak_load_memory(path: Path) -> tuple[int, int]:
    """Peak bytes allocated while loading and running FK, and the bytes of
    the arrays kept (rotations, root positions, translations, world positions)."""
    tracemalloc.start()
    motion = read_bvh(path)
    positions = motion.world_positions()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    held = (
        motion.rotations.nbytes
        + motion.root_positions.nbytes
        + sum(t.nbytes for t in motion.translations.values())
        + positions.nbytes
    )
    return peak, held


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=9, help="runs of DASKEL's code")
    parser.add_argument("--peer-repeat", type=int, default=3, help="runs of bvhio and bvh")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as folder:
        path = build_benchmark_file(Path(folder))
        size = path.stat().st_size
        motion = read_bvh(path)
        joint_frames = motion.frame_count * motion.skeleton.joint_count

        ours_total, positions = median_seconds(
            lambda: read_bvh(path).world_positions(), args.repeat
        )
        ours_read, _ = median_seconds(lambda: read_bvh(path), args.repeat)
        ours_fk, _ = median_seconds(motion.world_positions, args.repeat)
        ours_write, _ = median_seconds(lambda: format_bvh(motion), max(3, args.repeat // 3))
        parse_time, _ = median_seconds(lambda: bvh_package_parse(path), args.peer_repeat)
        bvh_time, _ = median_seconds(lambda: bvh_package_floats(path), args.peer_repeat)
        bvhio_time, reference = median_seconds(
            lambda: bvhio_world_positions(path), args.peer_repeat
        )
        peak, held = peak_load_memory(path)

    difference = np.abs(positions - np.asarray(reference) * motion.skeleton.unit).max()
    print(
        f"BVH: {motion.skeleton.joint_count} joints, {motion.frame_count} frames, "
        f"{size / 1e6:.2f} MB; Python {platform.python_version()}, numpy {np.__version__}, "
        f"scipy {scipy.__version__}, {os.cpu_count()} CPUs"
    )
    print(f"{'':44s} {'median':>10s} {'vs ours':>9s}")
    rows = [
        ("DASKEL read_bvh + world_positions", ours_total, None),
        ("DASKEL read_bvh", ours_read, None),
        ("DASKEL world_positions (FK)", ours_fk, None),
        ("DASKEL format_bvh (writer)", ours_write, None),
        ("bvhio readAsHierarchy + world positions", bvhio_time, bvhio_time / ours_total),
        ("bvh Bvh(text): its parse alone", parse_time, parse_time / ours_total),
        ("bvh Bvh(text) + floats of all frames", bvh_time, bvh_time / ours_total),
    ]
    for name, seconds, ratio in rows:
        times = f"{ratio:8.1f}x" if ratio else ""
        print(f"{name:44s} {seconds * 1e3:8.1f} ms {times:>9s}")
    print(
        f"bvh parse alone vs DASKEL read_bvh + world_positions: {parse_time / ours_total:.1f}x "
        f"(target 10x); vs DASKEL read_bvh alone: {parse_time / ours_read:.1f}x"
    )
    print(f"forward kinematics: {joint_frames / ours_fk / 1e6:.1f} million joint-frames per second")
    print(
        f"peak memory of read + FK: {peak / 1e6:.1f} MB for {held / 1e6:.1f} MB of arrays "
        f"kept ({peak / held:.2f}x; the file itself is {size / 1e6:.1f} MB)"
    )
    reach = np.abs(positions).max()
    print(
        f"largest difference from bvhio's world positions: {difference:.1e} m, with coordinates "
        f"up to {reach:.0f} m (bvhio computes in float32: {np.spacing(np.float32(reach)):.0e} m "
        f"apart there)"
    )


if __name__ == "__main__":
    main()
