"""CLI command groups; each module has ``register(app)`` (see :mod:`easdst.cli`)."""
