"""PAC2002 / MF5.2 tire model: stdlib + numpy only, never ROS.

Public API (DESIGN.md): read_tir, parse_tir, write_tir, TireParams, SCALING_NAMES,
evaluate, mfeval, forces, Outputs, COLUMNS, Mode.
"""

from pac2002_ros.model.keys import SCALING_NAMES
from pac2002_ros.model.modes import Mode
from pac2002_ros.model.params import TireParams, check_scaling, parse_tir, read_tir, write_tir
from pac2002_ros.model.steady_state import COLUMNS, Outputs, evaluate, forces, mfeval

__all__ = ['COLUMNS', 'SCALING_NAMES', 'Mode', 'Outputs', 'TireParams', 'check_scaling',
           'evaluate', 'forces', 'mfeval', 'parse_tir', 'read_tir', 'write_tir']
