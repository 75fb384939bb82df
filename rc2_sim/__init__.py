"""rc2_sim package."""
