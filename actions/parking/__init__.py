"""Parking behaviours: find the slot from the park sign (``slot``), plan and track the manoeuvre
(``manoeuvre``), or the vendor's timed script (``vendor``); their keys and settings."""
