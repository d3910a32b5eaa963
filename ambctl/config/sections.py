"""The config's sections as pydantic models: unknown keys forbidden, all frozen."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .fields import ControllerType, Matrix, Names, Seconds, Vector, WeightSpec

class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SecondOrderPlant(_Section):
    """M q'' + C q' + K q = F u."""

    M: Matrix = Field(description="mass matrix [kg], symmetric positive definite")
    K: Matrix = Field(description="stiffness matrix [N/m]")
    F: Matrix = Field(description="force input matrix, one column per input")
    C: Matrix | None = Field(None, description="damping matrix [N s/m]; zero if omitted")
    dofs: Names | None = Field(None, description="names of the degrees of freedom")


class StateSpacePlant(_Section):
    """x' = A x + B u."""

    A: Matrix = Field(description="state matrix [1/s]")
    B: Matrix = Field(description="input matrix, one column per input")
    states: Names | None = Field(None, description="names of the states")


class PlantSection(_Section):
    """The plant: exactly one of ``second_order`` and ``state_space``."""

    second_order: SecondOrderPlant | None = None
    state_space: StateSpacePlant | None = None
    inputs: Names | None = Field(None, description="names of the inputs (forces)")

    @model_validator(mode="after")
    def _one_form(self):
        if (self.second_order is None) == (self.state_space is None):
            raise ValueError("expected exactly one of second_order, state_space")
        return self


class WeightsSection(_Section):
    """Cost weights: 'energy' (Q only), a number (times I), a list (diagonal) or a matrix."""

    Q: WeightSpec = Field(description="state weight; 'energy' is blockdiag(K, M)")
    R: WeightSpec = Field(description="force weight, positive definite")
    S: WeightSpec | None = Field(None, description="force-rate weight (lqr_rate), "
                                                   "positive definite")


class ControllerSection(_Section):
    type: ControllerType = Field(description="the controller to design")
    compare: tuple[ControllerType, ...] = Field(
        (), description="also design these, evaluated on the same cost")


class InitialState(_Section):
    """Initial state: q and qdot for a second-order plant, x for a state-space one."""

    q: Vector | None = Field(None, description="initial displacements [m]")
    qdot: Vector | None = Field(None, description="initial velocities [m/s]")
    x: Vector | None = Field(None, description="initial state (state-space plant)")
    u: Vector | None = Field(None, description="initial force (lqr_rate); zero if omitted")


class SimulateSection(_Section):
    initial: InitialState
    t_end: Seconds = Field(description="horizon [s]")
    dt: Seconds = Field(description="output sample interval [s]")


class OutputSection(_Section):
    dir: str | None = Field(None, description="output folder; default out/<config file name>")
    plots: bool = Field(True, description="write PNG plots")


class Config(_Section):
    """A whole ambctl config."""

    name: str | None = Field(None, description="short name of the machine or case")
    description: str | None = None
    plant: PlantSection
    weights: WeightsSection
    controller: ControllerSection
    simulate: SimulateSection | None = None
    output: OutputSection = OutputSection()

    @property
    def kinds(self) -> tuple[str, ...]:
        """The controller types to design: the main one first, then those compared."""
        return (self.controller.type,) + tuple(
            k for k in dict.fromkeys(self.controller.compare) if k != self.controller.type)
