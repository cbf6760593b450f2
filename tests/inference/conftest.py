"""The orchard pipeline and its model file, shared by the replay tests of this folder."""

from orchard_replay import fitted, model_file, table  # noqa: F401 (fixtures)
