"""Chapter 4 of the thesis as a reproducible experiment (tables 4.2 and 4.3), and the energy experiment
that goes beyond it (:mod:`powerfit.experiment.energy`: energy-aware paths on two robots)."""

from powerfit.experiment.bound import LowerBound, energy_lower_bound
from powerfit.experiment.runner import ExperimentSettings, RunSpec, plan_specs, run_experiment, run_one

__all__ = [
           "ExperimentSettings",
           "LowerBound",
           "RunSpec",
           "energy_lower_bound",
           "plan_specs",
           "run_experiment",
           "run_one",
]
