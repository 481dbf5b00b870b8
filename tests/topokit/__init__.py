"""Tests of topokit."""
