"""The ColorChecker finder on seeded synthetic phone photographs
(calibration.sim.chart_photos): per kind of difficulty, how many charts
are registered right, refused, or registered wrong (the count that must
stay 0), and how many that must be refused (cut by the frame, far out of
focus) were accepted; then the colour check's margins on seeded cameras:
the worst CIEDE2000 residuals of true readings against the best of every
wrong reading order and shifted placement.

Usage: python bench/chart_registration.py [--photos 200] [--first 5000] [--cameras 1000]
"""

from __future__ import annotations

import collections
import sys
import time
from pathlib import Path

import numpy as np
from common import bench_arguments  # bench/ is on sys.path when run as a script

from calibration import chart
from calibration.sim.chart_photos import KINDS, ChartPhoto, chart_colours, chart_photo, phone_tone
from calibration.tone import srgb_decode

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "calibration"))


def decode(photo: ChartPhoto) -> tuple[np.ndarray, str]:
    import cv2

    codes = cv2.imdecode(np.frombuffer(photo.data, np.uint8), cv2.IMREAD_UNCHANGED)[..., ::-1]
    if codes.dtype == np.uint16:
        return np.ascontiguousarray(codes / 65535.0, dtype=np.float32), "linear"
    return np.ascontiguousarray(srgb_decode(codes / 255.0), dtype=np.float32), "srgb"


def outcome(photo: ChartPhoto) -> str:
    image, encoding = decode(photo)
    try:
        reading = chart.find_chart(image, "synthetic", encoding)
    except chart.ChartError:
        return "refused"
    error = np.linalg.norm(reading.centres - photo.centres, axis=1).max() / photo.pitch
    if error >= 0.25:
        return "WRONG"
    return "accepted-must-refuse" if photo.must_refuse else "right"


def photographs(count: int, first: int) -> None:
    table: dict[str, collections.Counter[str]] = {kind: collections.Counter() for kind in KINDS}
    seconds = 0.0
    for seed in range(first, first + count):
        photo = chart_photo(seed, KINDS[seed % len(KINDS)])
        start = time.perf_counter()
        result = outcome(photo)
        seconds += time.perf_counter() - start
        key = f"{result} (must refuse)" if photo.must_refuse and result == "refused" else result
        table[photo.kind][key] += 1
    print(f"{count} photographs, seeds {first}-{first + count - 1}, 1200-1600 px long side")
    columns = ["right", "refused", "refused (must refuse)", "accepted-must-refuse", "WRONG"]
    print(f"  {'kind':<16}" + "".join(f"{c:>24}" for c in columns))
    total: collections.Counter[str] = collections.Counter()
    for kind, counts in table.items():
        total.update(counts)
        print(f"  {kind:<16}" + "".join(f"{counts[c]:>24}" for c in columns))
    print(f"  {'all':<16}" + "".join(f"{total[c]:>24}" for c in columns))
    findable = total["right"] + total["refused"]
    print(
        f"found right: {total['right']} of {findable} that need not be refused "
        f"({total['right'] / max(findable, 1):.0%}); wrong: {total['WRONG']}; "
        f"must-refuse accepted: {total['accepted-must-refuse']}; "
        f"finder {seconds / count:.2f} s per photograph"
    )


def margins(cameras: int) -> None:
    from test_chart import READING_ORDERS, _surroundings

    rng = np.random.default_rng(99)
    readings = []
    for _ in range(cameras):
        linear = chart_colours(rng) * rng.uniform(0.3, 0.95)
        noisy = linear + rng.normal(0, 0.003, linear.shape)
        readings.append(srgb_decode(phone_tone(rng, np.clip(noisy, 0, 1))))
    true = chart.fit_errors(np.stack(readings))
    wrong = [
        r[order.ravel()] for r in readings for n, order in READING_ORDERS.items() if n != "as is"
    ]
    placements = [p for p in chart.placements() if p.describe() != "as found"]
    for reading in readings[: max(1, cameras // 10)]:
        cells = _surroundings(rng, reading)
        wrong += [cells[p.rows, p.columns] for p in placements]
    false = chart.fit_errors(np.stack(wrong))
    print(
        f"colour check, {cameras} seeded cameras: true readings mean ΔE00 at most "
        f"{true.mean(axis=1).max():.1f} (max at most {true.max(axis=1).max():.1f}); "
        f"{len(wrong)} wrong orders and placements mean at least {false.mean(axis=1).min():.1f} "
        f"(max at least {false.max(axis=1).min():.1f}); limits {chart.FIT_MEAN_LIMIT} / "
        f"{chart.FIT_MAX_LIMIT}"
    )


def main() -> None:
    arguments = bench_arguments(__doc__, photos=200, first=5000, cameras=1000)
    photographs(arguments.photos, arguments.first)
    margins(arguments.cameras)


if __name__ == "__main__":
    main()
