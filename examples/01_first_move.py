# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A first move: PID against PID + NIASA
#
# The default stage (after the paper's Aerotech ALS-130H), the factory PID (100 Hz crossover,
# 35° phase margin on the linear loop) and NIASA with the paper's parameters (eq. 4:
# τ_d = 0.01 s, σ̂ = 4 N/µm, fĉ = 0.6 N). One 5 mm move at 1 m/s², both controllers on the same
# noise (same seed).

# %%
import matplotlib.pyplot as plt
import niasa
import numpy as np
from niasa.units import N_per_um, nm

stage = niasa.Stage.als130h()
pid = niasa.tunings.factory(stage)
ctrl = niasa.Niasa(pid, tau_d=0.01, sigma_hat=4 * N_per_um, fc_hat=0.6)
move = niasa.profiles.point_to_point(5e-3, accel=1.0)

traces = {
    name: niasa.simulate(stage, c, move, duration=1.5, seed=0)
    for name, c in {"PID": pid, "PID+NIASA": ctrl}.items()
}

# %% [markdown]
# ## Settling times
#
# Seconds after the profile ends until the error stays inside each band (NaN: not within the
# record).

# %%
tolerances = np.array([3, 10, 20, 50, 100]) * nm
for name, tr in traces.items():
    ts = tr.settling_time(tolerances)
    cells = [f"±{t / nm:.0f} nm: {s * 1e3:6.1f} ms" for t, s in zip(tolerances, ts, strict=True)]
    print(f"{name:10s}", "  ".join(cells))

# %% [markdown]
# ## The settling tails
#
# Under PID the last nanometres creep: a stiff pre-rolling contact closed by the integrator,
# τ = (σ′ + kP)/kI ≈ 0.2 s. NIASA raises the integral gain in pre-rolling and cuts it to
# about 0.02 s.

# %%
fig, ax = plt.subplots()
for tr in traces.values():
    tr.plot(ax)
ax.set_ylim(-50, 50)
ax.legend(list(traces))

# %% [markdown]
# ## The friction the loop met
#
# The plant's friction (the truth) against NIASA's own Dahl model, driven by the measured
# position.

# %%
tr = traces["PID+NIASA"]
df = tr.to_pandas()  # indexed by time, plain column names, units in df.attrs["units"]
after = df[df.index >= tr.move_end]
print(df.attrs["units"]["friction"])
after[["friction", "friction_model"]].describe()
