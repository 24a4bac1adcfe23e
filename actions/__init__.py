"""Leaves that command the robot. ``update()`` never blocks; ``terminate()`` cancels the motion it started."""
