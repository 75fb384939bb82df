"""rc2_vision package."""
