"""Behaviours of the modes a person's body drives: fall alarm, posture control, clothing-colour control and
person following."""
