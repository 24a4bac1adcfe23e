"""Simulator-only tools: labelled frames for datasets, the detector's evaluation. They depend on the simulator
and perception; nothing but the command line depends on them."""
