"""Tests of brain_topokit."""
