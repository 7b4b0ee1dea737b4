"""Joint actuators: PD through MuJoCo position servos, and the LSTM actuator network; the
series-elastic actuator simulator that makes the net's training data, and the fitting."""

from leggedrl.envs.actuators.drives import ACTUATORS_DIR, LSTMNet, PDServos, resolve_drive
from leggedrl.envs.actuators.models import (
    SHIPPED_ANYMAL_NET,
    Actuator,
    ActuatorNet,
    LSTMActuator,
    PDActuator,
    load_lstm_actuator,
)

__all__ = [
    "ACTUATORS_DIR",
    "SHIPPED_ANYMAL_NET",
    "Actuator",
    "ActuatorNet",
    "LSTMActuator",
    "LSTMNet",
    "PDActuator",
    "PDServos",
    "load_lstm_actuator",
    "resolve_drive",
]
