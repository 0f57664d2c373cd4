"""Writes two_bumps.csv: two (1 − cos) bumps at 10 m/s, sampled every 0.01 s."""
import math

V = 10.0  # m/s


def bump(t, t0, h, l):
    s = t - t0
    return h / 2 * (1 - math.cos(2 * math.pi * V * s / l)) if 0 <= s <= l / V else 0.0


rows = [
    "# Two (1 − cos) bumps at 36 km/h (10 m/s), sampled every 0.01 s.",
    "# Generated for spec/vehicle_zoh.toml: bump 1 at 0.3 s (H = 0.05 m, L = 1.0 m),",
    "# bump 2 at 1.2 s (H = 0.03 m, L = 0.5 m).",
    "time,zr",
]
for i in range(200):
    t = i * 0.01
    rows.append(f"{t:.2f},{bump(t, 0.3, 0.05, 1.0) + bump(t, 1.2, 0.03, 0.5):.6f}")
with open("two_bumps.csv", "w") as f:
    f.write("\n".join(rows) + "\n")
