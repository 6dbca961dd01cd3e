# %% [markdown]
# # A rig design study from Python
#
# The rig design map (the Fig. 4.20 scene on the multibody rig over the inertia ratio J1/J2
# and the clutches' air gap) as a pandas table and a Matplotlib heatmap; then the rig model
# calibrated to a synthetic log, and checked against a second log it was not fitted to.
# `examples/python/rig_design.ipynb` is this script as a notebook; CI runs the script.
#
#     pip install ./python matplotlib
#     python examples/python/rig_design.py      # FOURS_EXAMPLE_OUT, FOURS_EXAMPLE_T_END

# %%
import os
from pathlib import Path

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import fours

OUT = Path(os.environ.get("FOURS_EXAMPLE_OUT", "recordings/python"))
# Seconds of each rig run: the sweep file's 120 s draw the thesis's map; 40 s keep CI short.
T_END = float(os.environ.get("FOURS_EXAMPLE_T_END", "40"))
OUT.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## The design map: 10 inertia ratios × 9 air gaps, 90 rig runs on every core

# %%
table = fours.sweep(fours.SCENES_DIR / "sweeps/rig-design-map.toml", set={"run.t_end": T_END},
                    out=OUT, no_plot=True)
assert len(table) == 90 and (table.status == "ok").all(), table.status.value_counts()
energy = table.pivot(index="rig.air_gap", columns="rig.inertia_ratio", values="stored_energy")
fig, ax = plt.subplots(figsize=(7, 4.5))
mesh = ax.pcolormesh(energy.columns, energy.index * 1e3, energy.values, shading="nearest")
ax.set_xscale("log")
ax.set_xticks([2, 5, 10, 20, 50], labels=["2", "5", "10", "20", "50"])
ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
ax.set_xlabel("inertia ratio J1/J2")
ax.set_ylabel("air gap [mm]")
ax.set_title(f"energy stored in the springs after {T_END:g} s")
fig.colorbar(mesh, ax=ax, label="stored energy [J]")
fig.savefig(OUT / "rig-design-map.png", dpi=120, bbox_inches="tight")
best = table.loc[table.stored_energy.idxmax()]
print(f"most energy stored: {best.stored_energy:.4g} J at J1/J2 = {best['rig.inertia_ratio']:.3g}, "
      f"air gap {best['rig.air_gap'] * 1e3:.3g} mm; figure {OUT / 'rig-design-map.png'}")

# %% [markdown]
# ## Calibration: J1, kθ1 and M_fc1 fitted to the synthetic log `rig-log-a.csv`
#
# The log was made by the rig of `scenes/measured/rig-truth.toml` (its θ1 quantised and noisy,
# logged one sample late); the fit starts from the thesis's values.

# %%
calibration = fours.SCENES_DIR / "measured/rig-calibration.toml"
runs = fours.fit(calibration, free=["plant.m1=0.121", "plant.k1=0.15", "plant.coulomb1=0.00809"],
                 out=OUT, name="rig-calibration")
fitted = fours.load_scene(OUT / "rig-calibration.fitted.toml")["plant"]
truth = fours.load_scene(fours.SCENES_DIR / "measured/rig-truth.toml")["plant"]
for key in ["m1", "k1", "coulomb1"]:
    error = fitted[key] / truth[key] - 1
    print(f"{key:9} fitted {fitted[key]:.6g}, truth {truth[key]:.6g} ({100 * error:+.2f} %)")
    assert abs(error) < 0.01, key
print(f"{len(runs)} runs")

# %% [markdown]
# ## The calibrated model against the log it was not fitted to

# %%
check = fours.compare(OUT / "rig-calibration.fitted.toml",
                      measured=fours.SCENES_DIR / "measured/rig-log-b.csv")
print(check.to_string(index=False))
assert check.set_index("signal").loc["x1", "fit"] > 95
