"""People and objects through MediaPipe's ``solutions`` API: pose, hands, faces, face mesh, selfie segmentation
and Objectron.

The value types (:mod:`.results`) and the workers' configuration (:mod:`.config`) import nothing heavy; the
workers (:mod:`.workers`) import MediaPipe only when one is built, after checking that every model file the
solution needs is inside the installed package (:mod:`.model_files`): nothing is ever downloaded at run time.
"""
