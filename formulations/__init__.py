"""The mathematics of edwa-opt, written once: unicycle dynamics, the admissible window, cost
terms, the discrete window search and the NMPC program. Pure functions and small frozen
dataclasses; no I/O, no plotting, no global state; nothing here imports edwa_opt."""
