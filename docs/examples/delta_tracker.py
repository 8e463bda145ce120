#!/usr/bin/env python3
"""Delta tracking on nullscope's `step.json` scene, in Python's standard library alone.

Writes one row per walk in the form `nullscope check` reads:

    python3 delta_tracker.py --walks 100000 --out samples.csv
    nullscope check assets/scenes/step.json samples.csv

`--bug NAME` plants one of the common bugs that `nullscope check` names (see BUGS), so that a
reader can see what each does to the samples and what the check says of it.
"""

import argparse
import math
import random

# step.json: mu_t is piecewise linear through these (t, mu) points, plus a homogeneous 0.1; the
# albedo is 0.8 everywhere; the majorant is the constant 3.5; the ray has length 4.
POINTS = [(0.0, 0.5), (1.0, 0.5), (1.0, 3.0), (2.5, 3.0), (2.5, 0.2), (4.0, 0.2)]
FOG = 0.1
ALBEDO = 0.8
SIGMA_MAJ = 3.5
LENGTH = 4.0

BUGS = {
    "none": "the right tracker",
    "all-real": "every tentative collision is taken as real",
    "not-bounding": "a majorant of 2.0, below the step's 3.1",
    "local-step": "each step drawn with mu_t at the current point instead of the majorant",
    "ray-marching": "ray marching with a step of 0.3 in place of delta tracking",
    "missing-albedo": "every real collision scatters",
    "doubled-albedo": "the albedo applied twice: scatter with probability albedo^2",
    "t-reported": "with --estimates: a transmittance written in place of the escape indicator",
    "lookup-offset": "mu_t looked up a quarter unit ahead of the collision (shows in --trace)",
}


def sigma_t(t):
    """mu_t(t): the piecewise-linear part (right-continuous at a jump) plus the fog."""
    for (t0, mu0), (t1, mu1) in zip(POINTS, POINTS[1:]):
        if t0 <= t < t1:
            return mu0 + (mu1 - mu0) * (t - t0) / (t1 - t0) + FOG
    return POINTS[-1][1] + FOG


def free_path(rng, bug, trace=None):
    """One walk of delta tracking: (distance, weight, event). Each event goes to `trace`, a
    list, as (t, event, u, sigma_maj, sigma_t, weight) when one is given."""
    sigma_maj = 2.0 if bug == "not-bounding" else SIGMA_MAJ
    if bug == "ray-marching":
        return ray_marched(rng)
    t = 0.0
    while True:
        rate = sigma_t(t) if bug == "local-step" else sigma_maj
        t -= math.log(1.0 - rng.random()) / rate
        if t >= LENGTH:
            if trace is not None:
                trace.append((LENGTH, "escape", None, None, None, 1.0))
            return LENGTH, 1.0, "escape"
        mu = sigma_t(t + 0.25 if bug == "lookup-offset" else t)
        u = rng.random()
        if bug == "all-real" or u * sigma_maj < mu:
            event = real_event(rng, bug)
            if trace is not None:
                trace.append((t, event, u, sigma_maj, mu, 1.0))
            return t, 1.0, event
        if trace is not None:
            trace.append((t, "null", u, sigma_maj, mu, 1.0))


def ratio_tracked(rng):
    """Ratio tracking's T(L): the product of 1 - mu_t/mu_maj over the tentative collisions."""
    t, ratio = 0.0, 1.0
    while True:
        t -= math.log(1.0 - rng.random()) / SIGMA_MAJ
        if t >= LENGTH:
            return ratio
        ratio *= 1.0 - sigma_t(t) / SIGMA_MAJ


def real_event(rng, bug):
    """Absorption or scattering, by the albedo (or the bug's mistake with it)."""
    if bug == "missing-albedo":
        return "scattering"
    probability = ALBEDO * ALBEDO if bug == "doubled-albedo" else ALBEDO
    return "scattering" if rng.random() < probability else "absorption"


def ray_marched(rng, step=0.3):
    """Ray marching: the optical depth summed step by step at each step's midpoint."""
    target = -math.log(1.0 - rng.random())
    t, depth = 0.0, 0.0
    while t < LENGTH:
        h = min(step, LENGTH - t)
        mu = sigma_t(t + 0.5 * h)
        if depth + mu * h >= target:
            t += (target - depth) / mu
            return t, 1.0, real_event(rng, "none")
        depth += mu * h
        t += h
    return LENGTH, 1.0, "escape"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walks", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--bug", choices=sorted(BUGS), default="none")
    parser.add_argument("--estimates", action="store_true",
                        help="write one estimate of T(L) per walk (the escape indicator)")
    parser.add_argument("--out", required=True)
    parser.add_argument("--trace", help="also write every event of every walk to this CSV, "
                        "for `nullscope check SCENE --trace` and `nullscope open SCENE --trace`")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    trace = [] if args.trace else None
    with open(args.out, "w") as out:
        out.write("estimate\n" if args.estimates else "distance,weight,event\n")
        for walk in range(args.walks):
            if args.estimates and args.bug == "t-reported":
                out.write(f"{ratio_tracked(rng)!r}\n")
                continue
            events = [] if trace is not None else None
            distance, weight, event = free_path(rng, args.bug, events)
            if trace is not None:
                trace.extend((walk,) + e for e in events)
            if args.estimates:
                out.write("1\n" if event == "escape" else "0\n")
            else:
                out.write(f"{distance!r},{weight!r},{event}\n")
    if trace is not None:
        with open(args.trace, "w") as out:
            out.write("walk,t,event,u,sigma_maj,sigma_t,weight\n")
            for row in trace:
                out.write(",".join("" if x is None else repr(x) if isinstance(x, float) else str(x)
                                   for x in row) + "\n")


if __name__ == "__main__":
    main()
