"""Hardware abstraction: small protocols the actions talk to, and the backends behind them.

Backends: ``sim`` (default, :mod:`roverbt.hardware.sim`), ``none`` (records commands, for perception-only runs).
"""
