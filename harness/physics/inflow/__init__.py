"""Time-varying and turbulent inflow: InflowWind v5 steady, uniform and TurbSim full-field wind.

Every field has ``velocity(t, positions)`` (inertial OpenFAST/IEC frame, (..., 3) m in,
(..., 3) m/s out), ``hub_velocity(t)`` and ``describe()``; build one with
:func:`wind_field_from_case`.  :func:`rotor_average_wind_x` is AeroDyn's ``RtVAvgxh``; :func:`inflow_channels`
gives InflowWind's ``Wind1VelX/Y/Z``.
"""

from harness.physics.inflow.base import WindField
from harness.physics.inflow.channels import INFLOW_UNITS, inflow_channels
from harness.physics.inflow.errors import InflowError, WindFileError, WindInputError, WindRangeError
from harness.physics.inflow.factory import WIND_TYPES, wind_field_from_case
from harness.physics.inflow.rotor_average import rotor_average_wind, rotor_average_wind_x
from harness.physics.inflow.turbsim import TurbSimField, TurbSimGrid, read_turbsim, write_turbsim
from harness.physics.inflow.uniform import SteadyWindField, UniformWindField, UniformWindTable, read_uniform_wind

__all__ = [
    "WindField",
    "INFLOW_UNITS",
    "inflow_channels",
    "SteadyWindField",
    "UniformWindField",
    "UniformWindTable",
    "read_uniform_wind",
    "TurbSimField",
    "TurbSimGrid",
    "read_turbsim",
    "write_turbsim",
    "wind_field_from_case",
    "WIND_TYPES",
    "rotor_average_wind",
    "rotor_average_wind_x",
    "InflowError",
    "WindFileError",
    "WindInputError",
    "WindRangeError",
]
