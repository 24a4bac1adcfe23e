"""Leaves that read the blackboard and answer SUCCESS or FAILURE; stale data counts as absent."""
