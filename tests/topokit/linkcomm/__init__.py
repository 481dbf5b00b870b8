"""Tests of topokit.linkcomm."""
