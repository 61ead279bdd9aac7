"""Data package: body models (``*.yaml``) and built-in scenarios (``scenarios/``)."""
