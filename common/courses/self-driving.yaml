# The self-driving course: the vendor's mat laid out on a longer loop, with a junction.
# Distances in metres, angles in degrees, colours RGB 0..255. `s` is the arc length along the loop's
# yellow edge line from the middle of the bottom straight, driving clockwise; `lateral` the offset from
# that line, positive to the left (outside the loop).
#
# The route: from the start on the left side, round the top-left corner onto the top straight: stop line,
# crosswalk and traffic light; then a sign before the junction. Where the branch `shortcut` leaves the
# loop, a right sign sends the car down the shortcut (inside the loop) and a go sign (or none) straight on
# round the far corners; both ways meet again on the bottom straight, where the park sign and the parking
# area are.
name: self-driving
mat:
  size: [5.6, 3.0]
colors:
  floor: [128, 118, 104]
  mat: [58, 96, 70]
  backdrop: [196, 200, 206]
  asphalt: [72, 72, 78]
  yellow: [236, 196, 28]
  white: [236, 236, 236]
road:
  loop: {centre: [2.8, 1.5], size: [5.2, 2.6], corner_radius: 0.9, clockwise: true}
  lane_width: 0.36
  lanes: 2
  yellow_width: 0.03
  centre_line: {width: 0.02, dash: 0.10, gap: 0.10}
  inner_edge_width: 0.02
  outer_margin: 0.04
  inner_margin: 0.03
branches:
  # Leaves the top straight at x 3.4 to the right, runs down the middle of the loop and joins the bottom
  # straight at x 3.4: two right turns of the loop's corner radius. One lane, a white line on its right.
  - {name: shortcut, from_s: 7.628, pieces: [[arc, 0.9, -90], [line, 0.8], [arc, 0.9, -90]], lanes: 1}
start:
  s: 3.35                   # on the left side, heading up
  lane: 0
props:
  - {type: crosswalk, s: 5.778, length: 0.30, stripe: 0.05, gap: 0.05, stop_line: {distance: 0.10, width: 0.04}}
  # Beyond the crosswalk, where a car stopped at the stop line still sees it.
  - {type: traffic_light, s: 6.378, lateral: 0.12, height: 0.30}
  # The junction's sign (trials make it a right sign, a go sign, or take it away).
  - {type: sign, kind: right, s: 7.078, lateral: 0.12, height: 0.22, size: 0.10}
  - {type: sign, kind: park, s: 13.756, lateral: 0.12, height: 0.22, size: 0.10}
parking:
  # On the bottom straight after the junction's two ways meet; the same layout from the park sign as the
  # default course's.
  parallel: {s: 0.850, lateral: -0.54, length: 0.90, width: 0.32}
  perpendicular: {s: 0.650, lateral: -0.96, length: 0.42, width: 0.34}
  parked_car: {length: 0.32, width: 0.26}
  gap: 0.02
  wall: 0.05
  trial_start_s: 12.906
traffic_light:
  red_s: 6.0
  green_s: 8.0
