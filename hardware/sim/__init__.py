"""The built-in simulator: world data, camera renderer, chassis kinematics, ground-truth metrics."""
