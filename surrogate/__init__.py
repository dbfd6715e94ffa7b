"""railwear: surrogate package — sampling designs, Kriging (SMT KRG) fit/predict/MSE, validation,
optimisation, infill and adaptive infill rounds (:mod:`surrogate.adaptive`) on a table of inputs
and one output (knows nothing of railways).

Equations follow the paper's Kriging model (Eqs. 7–14) with the corrections of the domain brief
§11.1; see :mod:`surrogate.kriging`.
"""
from .adaptive import ADAPTIVE_OPTIONS, AdaptiveResult, AdaptiveRound, adaptive_minimum
from .design import (DESIGNS, bounds_from_data, centered_l2_discrepancy, check_bounds,
                     explicit_points, from_unit, full_grid, latin_hypercube, make_design,
                     to_unit, uniform_design)
from .errors import SurrogateError
from .infill import expected_improvement, propose_infill
from .kriging import (KRIGING_OPTIONS, KrigingSurrogate, LooResult, ValidationResult, blup,
                      check_options, gls_fit, kriging_mse)
from .optimise import (ConstrainedOptimum, Optimum, conditional_argmin, constrained_minimum,
                       grid_minimum, minimise, multistart_minimum, pso_minimum, surrogate_minimum)
from .table import ResultsTable, point_arrays, read_table, resolve_column, training_arrays

__all__ = [
    "SurrogateError",
    "DESIGNS", "bounds_from_data", "centered_l2_discrepancy", "check_bounds", "explicit_points",
    "from_unit", "full_grid", "latin_hypercube", "make_design", "to_unit", "uniform_design",
    "KRIGING_OPTIONS", "KrigingSurrogate", "LooResult", "ValidationResult", "blup",
    "check_options", "gls_fit", "kriging_mse",
    "ConstrainedOptimum", "Optimum", "conditional_argmin", "constrained_minimum", "grid_minimum", "minimise", "multistart_minimum",
    "pso_minimum", "surrogate_minimum",
    "expected_improvement", "propose_infill",
    "ADAPTIVE_OPTIONS", "AdaptiveResult", "AdaptiveRound", "adaptive_minimum",
    "ResultsTable", "point_arrays", "read_table", "resolve_column", "training_arrays",
]
