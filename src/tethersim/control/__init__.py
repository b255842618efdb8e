"""Control laws of the deployer (tension laws and length programmes)."""

from tethersim.control.tension import (
    LAWS,
    CallableTension,
    ConstantTension,
    ExponentialDeployment,
    LawContext,
    LawError,
    LinearFeedback,
    TensionLaw,
    UniformDeployment,
)

__all__ = [
    "LAWS",
    "CallableTension",
    "ConstantTension",
    "ExponentialDeployment",
    "LawContext",
    "LawError",
    "LinearFeedback",
    "TensionLaw",
    "UniformDeployment",
]
