"""The orchard pipelines and their model files, shared by the replay tests of this folder."""

from orchard_replay import (fitted, model_file, table, window_fitted,  # noqa: F401 (fixtures)
                            window_model_file)
