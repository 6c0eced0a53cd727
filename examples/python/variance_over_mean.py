"""Variance over mean of the density in the article's stochastic hybrid, with exact theory.

Runs configs/diffusion-stochastic-hybrid.toml (lattice walkers in cells 1-10, the
fluctuating diffusion PDE in 11-20, reservoirs at rho = 1000 on both sides) through
``arsim.run`` and plots var(rho_i) / <rho_i> per cell, the measured value with its
batch-means error bar and the exact theory as a line. At equilibrium the counts are
Poisson, so the ratio is 1/dx = 20 in the particle cells; the theory shows what the
handshake and the noisy continuum do to it in the others.

    python examples/python/variance_over_mean.py                  # the config as it is (~3 s)
    python examples/python/variance_over_mean.py --steps 40000    # a quick look

Needs arsim (pip install ./crates/ar-python) and matplotlib.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import arsim  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=str(REPO / "configs" / "diffusion-stochastic-hybrid.toml"))
    p.add_argument("--steps", type=int, default=None, help="measured steps per replica (default: the config's)")
    p.add_argument("--out", default="variance_over_mean.png", help="PNG to write")
    args = p.parse_args()

    ds = arsim.run(args.config, steps=args.steps, progress=True)
    ratio = ds["var"] / ds["mean"]
    # The error of the ratio is dominated by the variance's (the mean's relative error is
    # far smaller), so var_err / mean is its batch-means error.
    err = ds["var_err"] / ds["mean"]

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    particle = ds["region"] == "particle"
    for sel, label, colour in ((particle, "particles (lattice walkers)", "C0"), (~particle, "continuum (stochastic PDE)", "C1")):
        ax.errorbar(ds["cell"][sel], ratio[sel], yerr=err[sel], fmt="o", ms=4, capsize=2, color=colour, label=label)
    if "theory_var" in ds:
        ax.plot(ds["cell"], ds["theory_var"] / ds["theory_mean"], "k-", lw=1, label="exact theory")
    ax.axvline(float(ds["cell"][particle].max()) + 0.5, color="0.6", ls=":", lw=1)
    ax.set_xlabel("cell")
    ax.set_ylabel(r"var($\rho_i$) / $\langle\rho_i\rangle$")
    ax.set_title(f"stochastic hybrid: {ds.attrs['samples']} samples, {ds.attrs['steps']} steps per replica")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    z = abs((ratio - ds["theory_var"] / ds["theory_mean"]) / err).max() if "theory_var" in ds else float("nan")
    print(f"wrote {args.out}: var/mean {float(ratio.min()):.3f}..{float(ratio.max()):.3f}, largest z against theory {float(z):.2f}")


if __name__ == "__main__":
    main()
