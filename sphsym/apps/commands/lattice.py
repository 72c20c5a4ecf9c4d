"""``sphsym lattice``: the continuum results tested by SPH sums over particle lattices."""

from __future__ import annotations

import argparse
import json
import sys
from fractions import Fraction

import sphsym.deadline as deadline
from sphsym.api import cost
from sphsym.api.scene_file import lattice_options
from sphsym.apps import particles
from sphsym.apps.commands.common import budget, hold, recorded_command
from sphsym.apps.figures import lattice_convergence, lattice_noise
from sphsym.apps.lattices import LATTICES, check_memory
from sphsym.apps.outputs import folder, outputs
from sphsym.model import inputs
from sphsym.version import __version__


def lattice_command(args: argparse.Namespace) -> int:
    if args.scene:  # a particle scene's keys stand in for the options (checked below like the options)
        for option, text in lattice_options(args.scene).items():
            setattr(args, option, text)
    out = folder(args.out, "--out")
    files = outputs(*((out / n, n) for n in ("lattice-convergence.csv", "lattice-noise.csv", "lattice.json")))

    def numbers(text: str, what: str, *, positive: bool, most: int) -> list[float]:
        """Exact decimals, each checked against its range before any float is made (1e4000 overflows)."""
        vals = []
        for part in text.split(","):
            x = inputs.exact(part.strip(), what)
            if (positive and x <= 0) or x < 0 or x > most:
                raise inputs.InputError(f"{what} = {inputs.short_input(part.strip())}; accepted: numbers "
                                        f"{'> 0' if positive else '>= 0'} and at most {most}")
            vals.append(float(x))
        return vals

    lats = [s.strip() for s in args.lattice.split(",")]
    for lat in [*lats, args.noise_lattice]:
        if lat not in LATTICES:
            raise inputs.InputError(f"unknown lattice {lat!r}; accepted: {', '.join(LATTICES)}")
    w = inputs.positive(args.omega, "omega")
    if not Fraction(1, 1000) <= w <= 1000:
        raise inputs.InputError(f"omega = {inputs.short_input(args.omega)}; accepted for particle sums: 0.001..1000 "
                                "(the support's extent grows as max(omega, omega^-1/2))")
    convs = (list(particles.APPLICABLE) if args.convention == "chain"
             else [particles.kernel(args.omega, c.strip()).convention for c in args.convention.split(",")])
    ratios = numbers(args.h_ratios, "h0/dx", positive=True, most=64)
    sigmas = numbers(args.sigma, "sigma", positive=True, most=10)  # sigma 0: no noise to measure (the ratio was 0/0)
    noise_h = numbers(args.noise_h, "noise h0/dx", positive=True, most=64)[0]
    if not args.realisations.isascii() or not args.realisations.isdigit() or not 2 <= int(args.realisations) <= 10_000:
        raise inputs.InputError(f"realisations = {inputs.short_input(args.realisations)}; give 2..10000")
    # Both studies' memory is checked before either starts (the noise study's was found only after the first).
    check_memory(max(ratios) * particles.kernel(args.omega, convs[0], args.profile).reach + 1)
    check_memory(noise_h * max(particles.kernel(x, "consistent").reach for x in particles.NOISE_OMEGAS) + 1)
    # Every h0/dx must let the kernel reach a neighbour, or its sum is 0 and measures nothing.
    particles.check_reaches(particles.kernel(args.omega, convs[0], args.profile), ratios, lattices=lats,
                            offset=args.offset)
    particles.check_reaches(min((particles.kernel(x, "consistent") for x in particles.NOISE_OMEGAS),
                                key=lambda k: k.reach), [noise_h], lattices=[args.noise_lattice])
    reaches = [r * particles.kernel(args.omega, c, args.profile).reach for c in convs for r in ratios] * len(lats)
    noise_reach = noise_h * max(particles.kernel(x, "consistent").reach for x in particles.NOISE_OMEGAS)
    hold(cost.lattice_seconds(sums=reaches, realisations=int(args.realisations), sigmas=len(sigmas),
                                     noise_reach=noise_reach, glass="glass" in [*lats, args.noise_lattice]),
                budget(args), "the lattice study", "ask for fewer realisations, sigmas or h0/dx values")
    print("sphsym: lattice sums (convergence)", file=sys.stderr)
    conv_rows = particles.convergence(lattices=lats, conventions=convs, omega=args.omega, ratios=ratios,
                                      offset=args.offset, profile=args.profile)
    deadline.done("the lattice sums (convergence)")
    print("sphsym: perturbed lattices (noise)", file=sys.stderr)
    noise_rows = particles.noise(lattice=args.noise_lattice, sigmas=sigmas, h=noise_h,
                                 realisations=int(args.realisations))
    meta = {"generator": f"sphsym {__version__}", "command": recorded_command(args),
            "setting": f"unit number density, u_i = 0, C^k = 1, gamma = 5/3, profile {args.profile or 'monaghan-lattanzio'}"
                       " (convergence; the noise study uses the Monaghan-Lattanzio spline), paper ellipsoid",
            "not_applicable": ", ".join(c.code for c in particles.NOT_APPLICABLE) + " (reciprocal Jacobian: not a "
                              "vector field)"}
    files[0].write(particles.csv_text(conv_rows, meta))  # type: ignore[union-attr]
    files[1].write(particles.csv_text(noise_rows, meta))  # type: ignore[union-attr]
    summary = particles.summary(conv_rows, noise_rows)
    files[2].write(json.dumps({"metadata": meta, **summary}, indent=1) + "\n")  # type: ignore[union-attr]
    lattice_convergence(conv_rows, out)
    lattice_noise(noise_rows, out)
    if args.json:
        print(json.dumps({"metadata": meta, **summary}, indent=1))
        return 0
    for e in summary["convergence"]:  # an order the fit does not support in brackets, as in the README
        print(f"{e['lattice']:6} {e['convention']:20} " + "  ".join(
            f"dv{a}: continuum {e[a]['continuum']:.6f} sum {e[a]['sum']:.6f} order {particles.order_text(e[a])}"
            for a in "xz"))
    return 0
