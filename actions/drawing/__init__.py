"""Fingertip drawing: a trail of the index fingertip, started, lifted and cleared by hand gestures."""
