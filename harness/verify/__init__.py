"""Verification: metrics, comparison against references, tolerances, golden values and gates."""
