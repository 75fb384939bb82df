"""rc2_bringup package."""
