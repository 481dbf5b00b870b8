"""Tests of snn."""
