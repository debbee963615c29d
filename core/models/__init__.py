"""Models built in code: the demo bottle (models) and analytic shapes (primitives). Imports only
splines (and core.errors)."""
