"""Project-wide checks: architecture, documentation, docstrings, notebooks."""
