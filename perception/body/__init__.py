"""Body features: pure functions of MediaPipe Pose landmarks (and a frame, for the clothing's colour).

Each module holds one idea, the vendor's rule next to ours where both exist:

- :mod:`.landmarks`: the landmark indices and the left/right mirror.
- :mod:`.fall`: has the person fallen (the vendor's mean-height rule; ours from the torso's axis and the hips'
  height above the floor).
- :mod:`.posture`: which limb is raised (the vendor's distance ratios).
- :mod:`.akimbo`: hands on the hips (the vendor's signed angles; ours, indifferent to a left/right swap).
- :mod:`.clothing`: the shirt's colour and whether two colours match (the vendor's 2x2 patch; ours robust to
  lighting).
- :mod:`.distance`: how far ahead the person stands and at what bearing, for following.
- :mod:`.geometry`: landmark pixels in the camera model's frame and the rays through them (shared by the two
  above).

Nothing here touches a blackboard or a tree; everything is tested on hand-built landmark arrays.
"""
