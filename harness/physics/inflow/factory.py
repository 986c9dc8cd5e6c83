"""Build a wind field from plain case parameters (the case schema's ``[wind]`` table).

``wind_field_from_case`` maps the InflowWind input-file entries one to one:

==========================  ===========================  ==================================
argument                    InflowWind entry             used by
==========================  ===========================  ==================================
``wind_type``               WindType 1/2/3               "steady", "uniform", "turbsim"
``speed``                   HWindSpeed (m/s)             steady
``shear_exp``               PLexp                        steady
``ref_height``              RefHt / RefHt_Uni (m)        steady, uniform (turbsim: the file's)
``ref_length``              RefLength (m)                uniform
``file``                    FileName_Uni / FileName_BTS  uniform, turbsim
``propagation_dir_deg``     PropagationDir (deg)         all
``upflow_deg``              VFlowAng (deg)               all
==========================  ===========================  ==================================

A relative ``file`` is taken relative to ``base_dir`` (the folder of the case file), as
InflowWind takes it relative to its input file.
"""

from __future__ import annotations

from pathlib import Path

from harness.physics.inflow.base import WindField
from harness.physics.inflow.errors import WindInputError
from harness.physics.inflow.turbsim import TurbSimField
from harness.physics.inflow.uniform import SteadyWindField, UniformWindField

__all__ = ["wind_field_from_case", "WIND_TYPES"]

#: Accepted ``wind_type`` names and their InflowWind ``WindType``.
WIND_TYPES = {"steady": 1, "uniform": 2, "turbsim": 3}


def _wind_file(wind_type: str, file: str | Path | None, base_dir: str | Path | None) -> Path:
    if file is None or str(file).strip() == "":
        raise WindInputError(f"wind: type {wind_type!r} needs a file (InflowWind "
                             f"{'FileName_Uni' if wind_type == 'uniform' else 'FileName_BTS'})")
    path = Path(file)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    return path


def wind_field_from_case(
    wind_type: str = "steady",
    *,
    file: str | Path | None = None,
    speed: float | None = None,
    shear_exp: float = 0.0,
    ref_height: float = 90.0,
    ref_length: float | None = None,
    propagation_dir_deg: float = 0.0,
    upflow_deg: float = 0.0,
    base_dir: str | Path | None = None,
) -> WindField:
    """The wind field of a case; see the module docstring for the parameters.

    Raises :class:`WindInputError` for an unknown type or a missing/invalid parameter, and the
    readers' :class:`~harness.physics.inflow.errors.WindFileError` for a bad file.
    """
    kind = str(wind_type).strip().lower()
    if kind not in WIND_TYPES:
        raise WindInputError(f"wind: type must be one of {', '.join(WIND_TYPES)}, found {wind_type!r}")
    if kind == "steady":
        if speed is None:
            raise WindInputError("wind: type 'steady' needs a speed (InflowWind HWindSpeed, m/s)")
        return SteadyWindField(speed, ref_height, shear_exp, propagation_dir_deg, upflow_deg)
    path = _wind_file(kind, file, base_dir)
    if kind == "uniform":
        if ref_length is None:
            raise WindInputError("wind: type 'uniform' needs ref_length (InflowWind RefLength, m)")
        return UniformWindField.from_file(path, ref_height, ref_length, propagation_dir_deg, upflow_deg)
    return TurbSimField.from_file(path, propagation_dir_deg, upflow_deg)
