"""Robustness campaigns: many runs of the scenarios over seeds and perturbations, on Ray.

spec (the campaign file) -> plan (the runs, ids and seeds) -> perturb (each run's validated
Scenario) -> engine (Ray tasks, shared skills, atomic reports, resume) -> summary (Wilson
intervals per bin, failure causes) -> plots (PNG) and rerun_log (one .rrd).
"""
