"""roverbt: a behaviour-tree controller for small camera-guided robot cars, with a built-in simulator."""

__version__ = "0.1.0"
