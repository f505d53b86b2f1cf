"""Experiments built on edwa_opt: the paper's tables and figures, sweeps, benchmarks, CLI.

Modules:

- :mod:`comparisons.paper`: the paper's experiment (Tables 1-2, eq. 15, Figures 4-7), with
  the paper's published values from :mod:`comparisons.paper_values` beside ours;
- :mod:`comparisons.sweep`: the Monte Carlo comparison on seeded random scenes, resumable;
- :mod:`comparisons.stats`: t intervals, Wilson intervals, paired Wilcoxon tests;
- :mod:`comparisons.executors`: in-process, local process pool and Dask executors;
- :mod:`comparisons.episodes`: one episode as a picklable task and its top-level runner;
- :mod:`comparisons.results`: the append-only, crash-tolerant CSV of episode rows;
- :mod:`comparisons.tables`, :mod:`comparisons.figures`: printing and drawing;
- :mod:`comparisons.sweep_plots`: figures drawn from a sweep's episode rows;
- :mod:`comparisons.cli`: the ``edwa-opt`` command line.
"""
