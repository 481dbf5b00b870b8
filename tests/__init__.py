"""The tests, one folder per package (topokit, atlas, snn, brain_topokit) plus project-wide checks."""
