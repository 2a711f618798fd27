"""docs/calibration.md's coverage study: how often a population's nominal 90 % intervals of
the means, sds and correlations hold the truth, over repeated synthetic cohorts of 12 and
30 shooters x 4 fields (python/shoulderfire/analyses/population_coverage.py), for the
bootstrap and the Bayesian posterior. Prints the page's table.

    python benches/population_coverage.py [COHORTS]
"""
import sys
import time

from shoulderfire.analyses.population_coverage import coverage_study


def main() -> None:
    cohorts = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    print(f"{cohorts} cohorts each, nominal 90 %, 200 replicates; coverage (binomial se)\n")
    print("| shooters | method | mean | sd | r | time |")
    print("|---|---|---|---|---|---|")
    for shooters in (12, 30):
        for method in ("bootstrap", "bayes"):
            t0 = time.perf_counter()
            c = coverage_study(shooters, cohorts, method=method, replicates=200, seed=shooters, progress=True)
            cells = " | ".join(f"{100 * getattr(c, q):.0f} % ({100 * c.se[q]:.1f})" for q in ("mean", "sd", "r"))
            print(f"| {shooters} x 4 | {method} | {cells} | {time.perf_counter() - t0:.0f} s |", flush=True)


if __name__ == "__main__":
    main()
