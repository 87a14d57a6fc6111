"""Independent reference solutions used to verify the finite-element ribbon code."""

__all__ = []
