# Colour thresholds in the vendor's lab_config.yaml layout (OpenCV 8-bit LAB), tuned for the
# built-in simulator's mat under its lighting range. Replace with your own calibrated file on a
# real mat: `roverbt run MODE --lab-config /path/to/lab_config.yaml`.
lab:
  Stereo:
    yellow: {min: [80, 100, 160], max: [255, 160, 255]}
    white: {min: [200, 100, 100], max: [255, 156, 156]}
    red: {min: [0, 160, 130], max: [255, 255, 255]}
    green: {min: [0, 0, 0], max: [255, 110, 255]}
    blue: {min: [0, 0, 0], max: [255, 255, 100]}
    black: {min: [0, 0, 0], max: [60, 255, 255]}
size: {height: [480], width: [640]}
