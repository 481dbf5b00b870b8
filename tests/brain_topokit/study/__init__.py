"""Tests of brain_topokit.study."""
