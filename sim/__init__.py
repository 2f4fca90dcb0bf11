"""OCS Bench simulation core: the study's point-mass rocket, its reference model
and the range-correction loop. Pure numerics: no I/O, no web, no serial.

A config in, a result out:

    from sim import FlightConfig, simulate
    result = simulate(FlightConfig(wind_mps=22.0, reference_wind_mps=10.0, correction=True))
    result.range_m, result.apogee_m, result.flight_time_s
"""

from ._equations import WIND_MODELS, WindModel
from ._integrator import IntegrationError
from ._series import TimeSeries
from .atmosphere import density
from .calibration import CALIBRATION_RANGE_M, Calibration, calibrate_drag
from .config import FlightConfig, Tolerance
from .correction import CorrectionLoop
from .flight import FlightResult, fly_reference, simulate
from .motor import DragCurve, Motor, ThrustCurve
from .pitch import MaxRange, PitchSolution, UnreachableRangeError, max_range, solve_pitch
from .reference import ReferenceTrajectory
from .sensors import AltitudeSensor, IdealAltitudeSensor, IdealSpeedSensor, SpeedSensor
from .table2 import (
    PAPER_TABLE2,
    TABLE2_PITCH_RAD,
    TABLE2_REFERENCE_WIND_MPS,
    SweepRow,
    Table2Row,
    table2,
    wind_sweep,
)
from .vehicle import CALIBRATED_DRAG_COEFFICIENT, Vehicle
from .weather import Site, WindProfile

__all__ = [
    "CALIBRATED_DRAG_COEFFICIENT",
    "CALIBRATION_RANGE_M",
    "PAPER_TABLE2",
    "TABLE2_PITCH_RAD",
    "TABLE2_REFERENCE_WIND_MPS",
    "WIND_MODELS",
    "AltitudeSensor",
    "Calibration",
    "CorrectionLoop",
    "DragCurve",
    "FlightConfig",
    "FlightResult",
    "IdealAltitudeSensor",
    "IdealSpeedSensor",
    "IntegrationError",
    "MaxRange",
    "Motor",
    "PitchSolution",
    "ReferenceTrajectory",
    "Site",
    "SpeedSensor",
    "SweepRow",
    "Table2Row",
    "ThrustCurve",
    "TimeSeries",
    "Tolerance",
    "UnreachableRangeError",
    "Vehicle",
    "WindModel",
    "WindProfile",
    "calibrate_drag",
    "density",
    "fly_reference",
    "max_range",
    "simulate",
    "solve_pitch",
    "table2",
    "wind_sweep",
]
