"""The paper's design chart: rail displacement and tunnel vibration level against the
mat stiffness (cases 1-7 of Xu et al. 2014), with the 2 mm limit.

    pip install ./python matplotlib pandas
    python examples/python/stiffness.py --seeds 1      # about 1.5 minutes on 2 cores

Writes stiffness.png beside the working directory.
"""

import argparse

import matplotlib.pyplot as plt

import trackdyn

ap = argparse.ArgumentParser()
ap.add_argument("--seeds", type=int, default=1)
ap.add_argument("--out", default="stiffness.png")
args = ap.parse_args()

res = trackdyn.study("paper", seeds=args.seeds)
rule = res.design_rule
k, disp, level = zip(*rule["points"])  # (stiffness N/mm^3, rail displacement mm, tunnel level dB)

fig, ax1 = plt.subplots(figsize=(7, 4.5))
ax1.semilogx(k, disp, "o-", color="tab:blue", label="rail displacement")
ax1.axhline(rule["rail_displacement_limit_mm"], color="tab:blue", ls="--", lw=1, label="2 mm limit")
ax1.set_xlabel("mat stiffness (N/mm³)")
ax1.set_ylabel("maximum rail displacement (mm)", color="tab:blue")
ax2 = ax1.twinx()
ax2.semilogx(k, level, "s-", color="tab:red", label="tunnel vibration level")
ax2.set_ylabel("tunnel vibration level (dB)", color="tab:red")
ax1.set_title(f"Cases 1-7, {args.seeds} seed(s) per case")
fig.tight_layout()
fig.savefig(args.out, dpi=150)
print(res.design_rule_sentence)
print(f"wrote {args.out}")
