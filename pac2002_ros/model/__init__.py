"""PAC2002 / MF5.2 tire model: stdlib + numpy only, never ROS.

Public API (DESIGN.md): read_tir, parse_tir, write_tir, TireParams, SCALING_NAMES.
"""

from pac2002_ros.model.keys import SCALING_NAMES
from pac2002_ros.model.params import TireParams, check_scaling, parse_tir, read_tir, write_tir

# --- lead: add the evaluator exports here (evaluate, mfeval, Outputs, COLUMNS, MODELS) -------
# ---------------------------------------------------------------------------------------------

__all__ = ['SCALING_NAMES', 'TireParams', 'check_scaling', 'parse_tir', 'read_tir', 'write_tir']
