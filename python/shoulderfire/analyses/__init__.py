"""Analyses on top of the batch solver: designs, sensitivity (OAT, Sobol, Morris), Monte
Carlo, calibration, optimisation, comparisons and exports."""
