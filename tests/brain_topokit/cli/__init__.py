"""Tests of the topokit command (brain_topokit.cli)."""
