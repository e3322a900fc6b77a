"""The robot learns its site: terrain told from its own power as it drives (:mod:`.online`), a
belief per cell kept apart from its prior (:mod:`.belief`), a drive's learner and the maps it
reads and writes (:mod:`.drive`), and a site's runs fused into one terrain map (:mod:`.fuse`)."""

from powerfit.learn.belief import UNKNOWN, TerrainBelief
from powerfit.learn.drive import TerrainMap, load_terrain_map
from powerfit.learn.fuse import fuse_runs, read_run_evidence, write_site
from powerfit.learn.online import PowerLikelihood, TerrainLearner

__all__ = ["UNKNOWN", "PowerLikelihood", "TerrainBelief", "TerrainLearner", "TerrainMap", "fuse_runs",
           "load_terrain_map", "read_run_evidence", "write_site"]
