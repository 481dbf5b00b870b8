"""Tests of atlas.viewer."""
