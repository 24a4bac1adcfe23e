"""The self-driving course's behaviours: the light's debounce, the crosswalk and stop line, the junction's turn."""
