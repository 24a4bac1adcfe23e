"""Trials of the modes a person's body drives, in the simulator with drawn, scripted people.

Each trial is a scenario (people with paths and pose scripts, a duration, what truly happens) played through the
real tree and the real pose model in the lockstep simulator, and scored from the simulator's ground truth: the
scripts' times, the buzzer's and the chassis' records, where the car and the people really are. The trees know
none of it. ``falls``, ``postures``, ``clothing`` and ``following`` are the trial runners of ``fall-alarm``,
``posture-control``, ``clothing-control`` and ``person-following``.
"""
