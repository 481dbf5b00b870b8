"""Tests of topokit.motifs."""
