"""Blackboard keys of fingertip drawing."""

from roverbt.common.keys import Key

TRAIL = Key("/drawing/trail", "roverbt.actions.drawing.trail.Trail",
            "the fingertip drawing: its state (idle, drawing, lifted), its strokes in pixels, the last gesture")
