"""Experiments built on edwa_opt: the paper's tables and figures, sweeps, benchmarks, CLI."""
