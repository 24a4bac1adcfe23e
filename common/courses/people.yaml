# The people course: a mat with one scripted person for the modes that watch people (fingertip drawing).
# Distances in metres, angles in degrees, colours RGB 0..255; the world frame's x and y lie on the mat.
#
# The car starts on a small road loop at the mat's right end, at (4.6, 0.88) facing -x (the middle of the
# loop's bottom straight, driving clockwise); the road is there only because every course has one (the
# simulator's lane metrics and start pose come from it). The person stands 2.3 m ahead of the camera (which
# is 0.1 m ahead of the car's centre), facing the car, its left hand on its hip and its right hand raised, open
# and palm to the camera, drawing a loop in the air: at that distance, with the camera raised to bus servo 4 at
# 412 (the person-viewing posture; the fingertip-drawing mode raises it), MediaPipe Hands finds the open hand
# in nearly every frame (open palms facing the camera are found from about 1.9 m to 2.5 m; nearer, the raised
# hand leaves the frame's top, further it is too small). The fingers stay open, so the gesture reads "five" (or
# none): a drawn hand's curled fingers are not found reliably.
name: people
mat:
  size: [6.0, 3.0]
colors:
  floor: [128, 118, 104]
  mat: [58, 96, 70]
  backdrop: [196, 200, 206]
  asphalt: [72, 72, 78]
  yellow: [236, 196, 28]
  white: [236, 236, 236]
road:
  loop: {centre: [4.6, 1.5], size: [2.4, 1.6], corner_radius: 0.5, clockwise: true}
  lane_width: 0.36
  lanes: 2
  yellow_width: 0.03
  centre_line: {width: 0.02, dash: 0.10, gap: 0.10}
start:
  s: 0.0
  lane: 0
people:
  # The script's format: roverbt.hardware.sim.people. The right hand's fingertip goes round four corners,
  # 0.75 s from one to the next (poses blend linearly), for 15 s; then the hand rests raised.
  - height: 1.7
    path:
      - [0.0, 2.2, 0.88, 0]       # [time_s, x, y, heading]: facing +x, towards the car
    poses:
      - [0.0, &a {preset: hands_on_hips, r_shoulder_flex: 60, r_shoulder_abd: -20, r_elbow: 90, r_shoulder_rot: 0,
                  r_forearm_rot: 180, r_wrist: 0}, 0.0]
      - [0.0, &b {preset: hands_on_hips, r_shoulder_flex: 60, r_shoulder_abd: 50, r_elbow: 90, r_shoulder_rot: 0,
                  r_forearm_rot: 180, r_wrist: 0}, 0.75]
      - [0.75, &c {preset: hands_on_hips, r_shoulder_flex: 25, r_shoulder_abd: 50, r_elbow: 115, r_shoulder_rot: 0,
                   r_forearm_rot: 180, r_wrist: 0}, 0.75]
      - [1.50, &d {preset: hands_on_hips, r_shoulder_flex: 25, r_shoulder_abd: -20, r_elbow: 115,
                   r_shoulder_rot: 0, r_forearm_rot: 180, r_wrist: 0}, 0.75]
      - [2.25, *a, 0.75]
      - [3.00, *b, 0.75]
      - [3.75, *c, 0.75]
      - [4.50, *d, 0.75]
      - [5.25, *a, 0.75]
      - [6.00, *b, 0.75]
      - [6.75, *c, 0.75]
      - [7.50, *d, 0.75]
      - [8.25, *a, 0.75]
      - [9.00, *b, 0.75]
      - [9.75, *c, 0.75]
      - [10.50, *d, 0.75]
      - [11.25, *a, 0.75]
      - [12.00, *b, 0.75]
      - [12.75, *c, 0.75]
      - [13.50, *d, 0.75]
      - [14.25, *a, 0.75]
