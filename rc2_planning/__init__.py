"""rc2_planning package."""
