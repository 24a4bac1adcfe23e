"""Trajectory optimisation with CasADi (IPOPT) for manoeuvres such as parking."""
