"""The worked example of docs/python.md: the Theorem 2 bound on |Xbar_tau|
against the simulated (1 - delta)-quantile of |X_t|, for the example plant.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/bound_vs_quantiles.py \
        reports/plants/example.toml docs/figures/python-bound-vs-quantiles.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import boundcheck

plant_file, figure = sys.argv[1], sys.argv[2]
plant = boundcheck.load_plant(plant_file)
b = boundcheck.bounds(plant)
q = b["quantities"]
delta = b["delta"]
print(f"{plant.name}: theorem applies: {b['theorem_applies']}, T0 = {q['T0']}, "
      f"tau0' = {q['tau0_prime_approx']:.4g}, ln K = {q['log_K']:.4g}")

# The simulated sub-sampled states |Xbar_tau| = |X_{kappa tau}|, trials x len(tau),
# and their quantiles across trials (the inverse empirical CDF, as the command).
sim = boundcheck.simulate(plant, trials=400, horizon=20000, seed=1)
tau = sim["tau"]
upper = np.quantile(sim["subsampled_state_norm"], 1 - delta, axis=0, method="inverted_cdf")
median = np.quantile(sim["subsampled_state_norm"], 0.5, axis=0, method="inverted_cdf")

# theorem:stability-bound-all-epsilon: with probability >= 1 - delta, for all tau,
# |Xbar_tau| < ln(2/delta) + ln(K lambda^tau + N3) (eqn:cor-stability-bound-all-epsilon-main-bound).
bound = boundcheck.theorem_bound(plant, tau)

fig, ax = plt.subplots(figsize=(7, 4.2))
ax.plot(tau[1:], bound[1:], label="Theorem 2 bound (probability 1 - δ)", color="#d55e00")
ax.plot(tau[1:], upper[1:], label=f"simulated {1 - delta:.2f}-quantile of |X̄_τ|", color="#0072b2")
ax.plot(tau[1:], median[1:], label="simulated median of |X̄_τ|", color="#0072b2", linestyle="--")
ax.set_xscale("log")
ax.set_yscale("log")
ax.set_xlabel("τ (t = κ τ)")
ax.set_ylabel("|X̄_τ|")
ax.set_title(f"{plant.name}: bound against {sim['trials']} simulated trials")
ax.legend()
fig.tight_layout()
fig.savefig(figure, dpi=90)
print(f"figure: {figure}")
