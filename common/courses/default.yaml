# The default world: a closed road loop on a mat of about the vendor's size (4 x 3 m).
# Distances in metres, angles in degrees, colours RGB 0..255. Positions of props are given along
# the road: `s` is the arc length along the yellow edge line from the start (the middle of the
# bottom straight, driving clockwise), `lateral` the offset from that line, positive to the left
# (outside the loop).
name: default
mat:
  size: [4.0, 3.0]
colors:
  floor: [128, 118, 104]
  mat: [58, 96, 70]
  backdrop: [196, 200, 206]
  asphalt: [72, 72, 78]
  yellow: [236, 196, 28]
  white: [236, 236, 236]
road:
  loop: {centre: [2.0, 1.5], size: [3.6, 2.6], corner_radius: 0.9, clockwise: true}
  lane_width: 0.36          # yellow-line centre to centre-line centre; the car drives the outer lane
  lanes: 2
  yellow_width: 0.03
  centre_line: {width: 0.02, dash: 0.10, gap: 0.10}
  inner_edge_width: 0.02    # continuous white line on the inside edge
  outer_margin: 0.04        # asphalt outside the yellow line
  inner_margin: 0.03        # asphalt inside the inner edge line
start:
  s: 10.05                  # on the bottom straight, before the crosswalk
  lane: 0                   # 0 = outer lane (yellow line on the left)
props:
  # Ground markings. A crosswalk spans the road; its stop line crosses the outer lane before it.
  - {type: crosswalk, s: 0.55, length: 0.30, stripe: 0.05, gap: 0.05, stop_line: {distance: 0.10, width: 0.04}}
  # Upright props, placed outside the yellow line. Sign kinds: go, right, park.
  - {type: traffic_light, s: 0.40, lateral: 0.12, height: 0.30}
  - {type: sign, kind: go, s: 2.50, lateral: 0.12, height: 0.22, size: 0.10}
  - {type: sign, kind: right, s: 7.85, lateral: 0.12, height: 0.22, size: 0.10}
  - {type: sign, kind: park, s: 4.60, lateral: 0.12, height: 0.22, size: 0.10}
parking:
  # On the top straight, after the park sign (s 4.60). Slot centres are given like props: `s`
  # along the yellow line, `lateral` from it. A run parks in one slot; its obstacles (parked cars
  # beside it, `gap` beyond its ends, and a kerb or end wall; see roverbt.planning.parking_scenes)
  # are there for that run. The controller knows only where a slot lies from the park sign and
  # what stands around it; it finds the sign itself.
  parallel: {s: 5.75, lateral: -0.54, length: 0.90, width: 0.32}        # in the inner lane, along the kerb
  perpendicular: {s: 5.55, lateral: -0.96, length: 0.42, width: 0.34}   # inside the loop, off the inner lane
  parked_car: {length: 0.32, width: 0.26}
  gap: 0.02                 # between a slot's end line and the parked car beyond it
  wall: 0.05                # kerb / end wall thickness
  trial_start_s: 3.75   # where `roverbt run parking` trials start (randomised around it), sign in view
traffic_light:
  # Timed cycle used unless scripted: seconds red, then seconds green. A script replaces the cycle:
  # `script: [[0, green], [12.5, red], [20, green]]` (sim seconds, state from then on); scenario code
  # can also call SimCar.script_light([...]) for one run.
  red_s: 6.0
  green_s: 8.0
