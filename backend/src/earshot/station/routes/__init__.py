"""The station's routes, one module per resource."""
