"""Joint actuators: PD through MuJoCo position servos, and the LSTM actuator network; the
series-elastic actuator simulator that makes the net's training data, and the fitting."""

from pathlib import Path

from leggedrl.envs.actuators.models import (
    SHIPPED_ANYMAL_NET,
    Actuator,
    ActuatorNet,
    LSTMActuator,
    PDActuator,
    load_lstm_actuator,
)

ACTUATORS_DIR = Path(__file__).resolve().parent  # shipped actuator nets live beside this file

__all__ = [
    "ACTUATORS_DIR",
    "SHIPPED_ANYMAL_NET",
    "Actuator",
    "ActuatorNet",
    "LSTMActuator",
    "PDActuator",
    "load_lstm_actuator",
]
