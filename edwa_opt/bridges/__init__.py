"""Bridges to other simulators. Each bridge imports its simulator lazily: ``import edwa_opt``
never needs it, and a missing one raises :class:`~edwa_opt.errors.OptionalDependencyError`
with the ``pip install`` line.

- :mod:`edwa_opt.bridges.irsim`: IR-SIM (``pip install 'edwa-opt[irsim]'``).
"""
