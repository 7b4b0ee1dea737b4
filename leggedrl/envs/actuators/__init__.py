"""Joint actuators: PD through MuJoCo position servos, a DC motor model, and the LSTM actuator network; the
series-elastic actuator simulator that makes the net's training data, and the fitting."""

from leggedrl.envs.actuators.drives import ACTUATORS_DIR, DCMotor, LSTMNet, PDServos, resolve_drive
from leggedrl.envs.actuators.models import (
    SHIPPED_ANYMAL_NET,
    Actuator,
    ActuatorNet,
    DCMotorActuator,
    LSTMActuator,
    PDActuator,
    load_lstm_actuator,
)

__all__ = [
    "ACTUATORS_DIR",
    "SHIPPED_ANYMAL_NET",
    "Actuator",
    "ActuatorNet",
    "DCMotor",
    "DCMotorActuator",
    "LSTMActuator",
    "LSTMNet",
    "PDActuator",
    "PDServos",
    "load_lstm_actuator",
    "resolve_drive",
]
