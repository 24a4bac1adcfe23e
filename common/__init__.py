"""The shared vocabulary every layer may use: class names, camera model, chassis geometry, 2-D geometry,
the course map, blackboard keys, stamped values and clocks. It imports nothing else of roverbt's."""
