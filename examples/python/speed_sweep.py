"""Sweep the train speed from 200 to 350 km/h on the reference track (paper case 3)
and plot the wheel-rail force, the rail displacement and the tunnel vibration level.

    pip install ./python matplotlib pandas
    python examples/python/speed_sweep.py          # about 1 minute on 2 cores

Writes speed_sweep.png and speed_sweep.csv.
"""

import matplotlib.pyplot as plt
import pandas as pd

import trackdyn

rows = []
for v in range(200, 351, 25):
    sc = trackdyn.Scenario.default().set("run.speed_km_h", v)
    r = trackdyn.run(sc, progress=False)
    rows.append({"speed_km_h": v, **r.maxima})
    print(f"{v} km/h: {r.maxima['wheel_rail_force_kn']:.1f} kN, "
          f"{r.maxima['rail_displacement_mm']:.3f} mm, {r.maxima['tunnel_vibration_level_db']:.1f} dB")
df = pd.DataFrame(rows).set_index("speed_km_h")
df.to_csv("speed_sweep.csv")

fig, axes = plt.subplots(3, 1, figsize=(6, 7), sharex=True)
for ax, key, label in zip(
    axes,
    ["wheel_rail_force_kn", "rail_displacement_mm", "tunnel_vibration_level_db"],
    ["wheel-rail force (kN)", "rail displacement (mm)", "tunnel level (dB)"],
):
    ax.plot(df.index, df[key], "o-")
    ax.set_ylabel(label)
axes[-1].set_xlabel("speed (km/h)")
fig.tight_layout()
fig.savefig("speed_sweep.png", dpi=150)
print("wrote speed_sweep.png and speed_sweep.csv")
